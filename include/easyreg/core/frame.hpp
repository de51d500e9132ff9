#pragma once
// One AHAT frame as the headset streams it (HoloLens 2 Research Mode, "AHAT" short-throw
// depth): 512x512 depth in mm along each pixel's ray, plus active brightness (reflectivity).
#include <cstdint>
#include <optional>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

inline constexpr int kAhatWidth = 512;
inline constexpr int kAhatHeight = 512;

/// Depth codes. Research Mode reports values >= 4090 as invalid; we keep the two reasons
/// apart because they mean different things to a user (too dark versus not illuminated).
namespace depth_code {
inline constexpr std::uint16_t kNoReturn = 0;          ///< no measurement at all
inline constexpr std::uint16_t kInvalidMin = 4090;     ///< every value >= this is invalid
inline constexpr std::uint16_t kLowSignal = 4093;      ///< too little reflected light
inline constexpr std::uint16_t kOutsideIllumination = 4095;  ///< outside the lit image circle
}  // namespace depth_code

[[nodiscard]] inline constexpr bool is_valid_depth(std::uint16_t d) {
    return d != depth_code::kNoReturn && d < depth_code::kInvalidMin;
}

struct Frame {
    int width = kAhatWidth;
    int height = kAhatHeight;
    std::vector<std::uint16_t> depth_mm;           ///< row-major, index v*width + u
    std::vector<std::uint16_t> active_brightness;  ///< row-major, same size as depth_mm
    std::int64_t host_ticks = 0;                   ///< host clock, 100 ns ticks
    std::uint64_t sequence = 0;                    ///< headset's frame counter
    std::optional<Pose> T_world_rig;               ///< head pose, when the headset sent one

    /// A frame of the given size with every pixel set to `fill_depth` and zero brightness.
    static Frame blank(int width = kAhatWidth, int height = kAhatHeight,
                       std::uint16_t fill_depth = depth_code::kNoReturn);

    [[nodiscard]] std::size_t pixel_count() const {
        return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    }
    [[nodiscard]] std::uint16_t depth_at(int u, int v) const { return depth_mm[v * width + u]; }
    /// True when the image arrays have the size the header fields promise.
    [[nodiscard]] bool consistent() const {
        return width > 0 && height > 0 && depth_mm.size() == pixel_count() &&
               active_brightness.size() == pixel_count();
    }
};

/// Per-frame counts a user wants to see (inspect, status lines).
struct FrameStats {
    std::size_t valid = 0;
    std::size_t low_signal = 0;
    std::size_t outside_illumination = 0;
    std::size_t no_return = 0;       ///< depth 0
    std::size_t other_invalid = 0;   ///< other codes >= 4090
    std::uint16_t min_depth_mm = 0;  ///< over valid pixels; 0 when there are none
    std::uint16_t max_depth_mm = 0;
};

[[nodiscard]] FrameStats frame_stats(const Frame& frame);

}  // namespace easyreg
