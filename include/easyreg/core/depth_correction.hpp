#pragma once
// The paper's region-specific depth-error correction ("Region-Specific Depth Sensor Error
// Correction"): AHAT reads skin and plastic a few mm too far and slightly tilted; a rigid
// correction (R, t) inside a region is applied to the measured points of that region before
// registration. The correction and its fit report; fitting it is registration's
// (easyreg/registration/depth_correction.hpp).
#include <vector>

#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

struct DepthCorrection {
    Pose T_corrected_measured = Pose::Identity();  ///< camera frame, mm
    Region region;                                  ///< camera frame; monostate: everywhere
};

/// Measured camera-frame points inside the correction's region moved by it; the rest (and
/// normals outside) unchanged. Normals inside are rotated.
[[nodiscard]] PointCloud apply_depth_correction(const DepthCorrection& correction, const PointCloud& measured);

/// Error of tool points against a measured surface: each point's distance to the surface, i.e.
/// to its foot on the plane through its 8 nearest measured points.
struct PointErrors {
    std::vector<double> distance_mm;  ///< one per paired tool point
    [[nodiscard]] double median_mm() const;
};

struct DepthCorrectionFit {
    DepthCorrection correction;
    int tool_points = 0, paired = 0;
    PointErrors before, after;          ///< the tool points inside the region
    double reduction = 0.0;             ///< 1 − median after / median before
};

}  // namespace easyreg
