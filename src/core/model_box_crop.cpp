#include "easyreg/core/model_box_crop.hpp"

namespace easyreg {

PointCloud crop_to_model_box(const PointCloud& scene, const Aabb& box, const Pose& T_camera_model, double margin) {
    const Pose T_model_camera = T_camera_model.inverse();
    const Vec3 lo = box.min - Vec3::Constant(margin), hi = box.max + Vec3::Constant(margin);
    const bool normals = scene.has_normals();
    PointCloud out;
    out.points.reserve(scene.size());
    if (normals) out.normals.reserve(scene.size());
    for (std::size_t i = 0; i < scene.size(); ++i) {
        const Vec3 m = T_model_camera * scene.points[i];
        if ((m.array() < lo.array()).any() || (m.array() > hi.array()).any()) continue;
        out.points.push_back(scene.points[i]);
        if (normals) out.normals.push_back(scene.normals[i]);
    }
    return out;
}

}  // namespace easyreg
