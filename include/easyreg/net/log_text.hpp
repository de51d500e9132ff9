#pragma once
// Text from a peer (HELLO device and app names, anything a client chose) goes into the log
// only through log_safe: a newline or an ANSI escape in a device name would otherwise forge
// log lines or rewrite the operator's terminal.
#include <cstddef>
#include <string>
#include <string_view>

namespace easyreg::net {

/// Printable ASCII kept; control bytes, backslash, DEL and bytes ≥ 0x80 written as \xNN;
/// cut to `max_chars` with "…(N bytes)" appended when longer.
[[nodiscard]] std::string log_safe(std::string_view peer_text, std::size_t max_chars = 80);

}  // namespace easyreg::net
