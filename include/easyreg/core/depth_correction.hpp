#pragma once
// The paper's region-specific depth-error correction ("Region-Specific Depth Sensor Error
// Correction"): AHAT reads skin and plastic a few mm too far and slightly tilted; a rigid
// correction (R, t) inside a region is applied to the measured points of that region before
// registration. The correction and its fit report; fitting it is registration's
// (easyreg/registration/depth_correction.hpp).
#include <algorithm>
#include <cmath>
#include <vector>

#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

struct DepthCorrection {
    /// Subtracted from each point's range along its own ray before (R, t): time-of-flight reads
    /// a material too far by about the same range on every ray, which no rigid motion removes
    /// over a wide region (the rays fan out). 0 is the paper's correction.
    double range_offset_mm = 0.0;
    /// Time-of-flight reads a tilted surface farther than one facing it (sub-surface scattering
    /// displaced along the normal shows as 1/cos θ along the ray): the range error grows by
    /// incidence_mm · (1 / max(cos θ, kIncidenceCosMin) − 1). θ needs the true surface's
    /// normal, so this part is applied against the placed model (easyreg/registration/
    /// incidence_correction.hpp), not by apply(). 0: none.
    double incidence_mm = 0.0;
    static constexpr double kIncidenceCosMin = 0.3;
    /// 1 / max(|cos θ|, kIncidenceCosMin) − 1: what incidence_mm is multiplied by.
    [[nodiscard]] static double incidence_factor(double cos_incidence) {
        return 1.0 / std::max(std::abs(cos_incidence), kIncidenceCosMin) - 1.0;
    }
    /// The incidence term's extra range (mm) at cos θ = `cos_incidence`.
    [[nodiscard]] double incidence_range_mm(double cos_incidence) const {
        return incidence_mm * incidence_factor(cos_incidence);
    }
    Pose T_corrected_measured = Pose::Identity();  ///< camera frame, mm
    Region region;                                  ///< camera frame; monostate: everywhere

    /// A measured camera-frame point corrected (whether or not it lies in the region).
    [[nodiscard]] Vec3 apply(const Vec3& measured) const {
        const double r = measured.norm();
        const Vec3 on_ray = r > range_offset_mm && r > 0 ? Vec3(measured * (1.0 - range_offset_mm / r)) : measured;
        return T_corrected_measured * on_ray;
    }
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
    /// Each paired tool point facing the camera within DepthCorrectionParams::
    /// min_incidence_fit_cos (camera frame, mm) with the range error the fitted correction left
    /// on its ray (mm, + = still read too far): how the bias varies across the surface
    /// (easyreg/registration/surface_bias.hpp). Empty from fits that pair by nearest point.
    std::vector<Vec3> residual_at;
    std::vector<double> residual_mm;
};

}  // namespace easyreg
