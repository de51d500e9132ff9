#pragma once
// Files of the depth-correction workflow: tool-traced points (CSV) in, the correction (JSON)
// out, read back by `serve` / `replay --correction`. Format: docs/calibration.md.
#include <filesystem>
#include <vector>

#include "easyreg/core/depth_correction.hpp"

namespace easyreg {

/// "x,y,z" per line in mm, camera frame; blank lines, '#' comments and a header line without
/// numbers are skipped. Throws InputError naming the file and line of anything else.
[[nodiscard]] std::vector<Vec3> read_tool_points_csv(const std::filesystem::path& path);

/// The fit as JSON: the transform, its region and the before/after statistics. Atomic write.
void save_depth_correction(const std::filesystem::path& path, const DepthCorrectionFit& fit);

/// Reads a file written by save_depth_correction. Throws InputError on a missing, malformed or
/// non-rigid transform (rotation not orthonormal within 1e-6).
[[nodiscard]] DepthCorrection load_depth_correction(const std::filesystem::path& path);

}  // namespace easyreg
