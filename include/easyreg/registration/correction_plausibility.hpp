#pragma once
// Whether a depth correction fitted from TOOL_POINTS can be what the sensor does. AHAT's
// material biases are a few millimetres (skin 7.6 ± 1.5 mm, Li et al. 2024); tool points traced
// off the surface fit a correction that moves the anatomy by that offset, with a good fit, and
// tracking then follows the wrong surface at a low RMSE. So a correction larger than any
// material bias, or one that fits its own tool points poorly, is refused, and the session keeps
// the correction it had.
#include <optional>
#include <string>

#include "easyreg/core/depth_correction.hpp"

namespace easyreg {

struct CorrectionLimits {
    double max_offset_mm = 10.0;     ///< |range offset| + |t|: the shift at a surface facing the camera
    double max_incidence_mm = 10.0;  ///< the range error's growth with tilt
    double max_rotation_deg = 3.0;
    /// Median tool-point range error after the correction, over the pairs facing the camera
    /// within 60° (DepthCorrectionFit::residual_mm; fits without them: `after`).
    double max_residual_mm = 2.0;
    double min_paired_fraction = 0.5;  ///< tool points that found the measured surface
};

/// nullopt when plausible, else what is not ("it would move the surface 11.8 mm; ...").
[[nodiscard]] std::optional<std::string> implausible_correction(const DepthCorrectionFit& fit,
                                                                const CorrectionLimits& limits = {});

}  // namespace easyreg
