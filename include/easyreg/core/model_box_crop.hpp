#pragma once
// The paper's AABB filter for tracking: only scene points inside the model's bounding box, at
// the predicted pose and grown by a margin, go to ICP.
#include "easyreg/core/types.hpp"

namespace easyreg {

/// Scene points (camera frame) that fall inside `model_box` (model frame) grown by
/// `margin_mm` on every side, with the model at `T_camera_model`. Normals are kept.
[[nodiscard]] PointCloud crop_to_model_box(const PointCloud& scene_camera, const Aabb& model_box,
                                           const Pose& T_camera_model, double margin_mm);

}  // namespace easyreg
