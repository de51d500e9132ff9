#pragma once
// Whether a camera model can un-project depth at all. A camera from a peer (HELLO) or a file
// can be well-formed and still useless: NaN or infinite coefficients, fx = 1e-300 (every ray
// the same), a table that is almost all holes. Such a camera gives no surface, so the server
// would never register and nothing would name the camera: it is refused up front instead.
#include <optional>
#include <string>

#include "easyreg/core/camera_model.hpp"

namespace easyreg {

struct CameraUsabilityLimits {
    double min_mapped_fraction = 0.25;   ///< AHAT maps every pixel; a lens model, most of them
    double min_pixel_pitch_deg = 0.005;  ///< angle between neighbouring rays near the centre
    double max_pixel_pitch_deg = 5.0;
};

/// nullopt when usable, else what is wrong ("maps 3 % of its pixels", ...).
[[nodiscard]] std::optional<std::string> camera_usability_problem(const CameraModel& camera,
                                                                  const CameraUsabilityLimits& limits = {});

}  // namespace easyreg
