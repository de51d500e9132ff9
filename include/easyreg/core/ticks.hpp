#pragma once
// Frame timestamps: 100 ns ticks (the HoloLens 2's QPC clock, which Research Mode stamps
// frames with), in every Frame, recording and message.
#include <cmath>
#include <cstdint>

namespace easyreg {

inline constexpr double kTicksPerSecond = 1e7;

[[nodiscard]] constexpr double ticks_to_seconds(std::int64_t ticks) { return static_cast<double>(ticks) / kTicksPerSecond; }
[[nodiscard]] inline std::int64_t seconds_to_ticks(double seconds) { return std::llround(seconds * kTicksPerSecond); }

}  // namespace easyreg
