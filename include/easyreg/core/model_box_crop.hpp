#pragma once
// The paper's AABB filter for tracking: only scene points inside the model's bounding box, at
// the predicted pose and grown by a margin, go to ICP.
#include <optional>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/depth_correction.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

/// Whether `p_model` (model frame) lies inside `model_box` grown by `margin_mm` on every side.
[[nodiscard]] inline bool inside_model_box(const Vec3& p_model, const Aabb& model_box, double margin_mm) {
    return (p_model.array() >= model_box.min.array() - margin_mm).all() &&
           (p_model.array() <= model_box.max.array() + margin_mm).all();
}

/// Scene points (camera frame) that fall inside `model_box` (model frame) grown by
/// `margin_mm` on every side, with the model at `T_camera_model`. Normals are kept.
[[nodiscard]] PointCloud crop_to_model_box(const PointCloud& scene_camera, const Aabb& model_box,
                                           const Pose& T_camera_model, double margin_mm);

/// The pixels whose measured points can land in that box once `correction` (when given) has
/// moved them, padded by `pad_px`: un-projecting only these gives `crop_to_model_box` the same
/// points as the whole frame would, at a fraction of the memory traffic. nullopt when part of
/// the box does not project into the image (behind the camera, beyond the lens): every pixel
/// may then see it.
[[nodiscard]] std::optional<PixelWindow> model_box_pixel_window(const CameraModel& camera, const Aabb& model_box,
                                                                const Pose& T_camera_model, double margin_mm,
                                                                const DepthCorrection* correction, int pad_px);

}  // namespace easyreg
