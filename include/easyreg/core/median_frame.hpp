#pragma once
// A still headset's surface from several frames: per pixel, the median of the valid depths.
#include <vector>

#include "easyreg/core/frame.hpp"

namespace easyreg {

/// Per pixel, the median of the frames' valid depths (mm); a pixel valid in at most half of
/// them is "no return". The first frame gives everything else (brightness, ticks, rig pose).
/// Frames of another size than the first are skipped. Throws std::invalid_argument when
/// `frames` is empty.
[[nodiscard]] Frame median_depth_frame(const std::vector<Frame>& frames);

}  // namespace easyreg
