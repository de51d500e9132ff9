#pragma once
// EasyREG values as packed OpenIGTLink v2 messages (bytes ready to send), through
// libopenigtlink: no wire format is written here by hand.
#include <cstdint>
#include <string>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg::igtl::detail {

using Bytes = std::vector<std::uint8_t>;

/// The message timestamp: our 100 ns host ticks as seconds + fraction.
struct Stamp {
    std::int64_t host_ticks = 0;
};

[[nodiscard]] Bytes transform_message(const std::string& device, const Pose& T_mm, Stamp stamp);
[[nodiscard]] Bytes string_message(const std::string& device, const std::string& text, Stamp stamp);
/// STATUS: `code` one of igtl::StatusMessage's codes.
[[nodiscard]] Bytes status_message(const std::string& device, int code, const std::string& error_name,
                                   const std::string& text, Stamp stamp);
/// POLYDATA with one vertex cell per point (float32, mm).
[[nodiscard]] Bytes polydata_message(const std::string& device, const std::vector<Vec3>& points, Stamp stamp);

}  // namespace easyreg::igtl::detail
