#pragma once
// Field of view of a camera model (paper: 40.3° × 64.8° RGB, 126.8° × 126.6° AHAT).
#include "easyreg/core/camera_model.hpp"

namespace easyreg {

struct FieldOfView {
    double horizontal_deg = 0.0;  ///< between the outermost valid rays of the optical-axis row
    double vertical_deg = 0.0;    ///< … and of the optical-axis column
    int axis_u = 0, axis_v = 0;   ///< the pixel whose ray is nearest the optical axis
};

/// Measured on the model's own per-pixel rays, so a unit-ray table (AHAT's image circle) and a
/// pinhole model are treated alike. Throws std::invalid_argument for a model without rays.
[[nodiscard]] FieldOfView field_of_view(const CameraModel& camera);

}  // namespace easyreg
