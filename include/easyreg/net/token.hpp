#pragma once
// The shared secret a headset or viewer sends in HELLO (and the web view in its URL). A token
// is what stands between the network and the patient's pose stream, so it must be one: a
// one-space or three-letter token is refused at start, not found out later.
#include <optional>
#include <string>

namespace easyreg::net {

inline constexpr std::size_t kMinTokenBytes = 8;

/// nullopt for an acceptable token (or the empty one: no token), else what is wrong with it.
[[nodiscard]] std::optional<std::string> token_problem(const std::string& token);

}  // namespace easyreg::net
