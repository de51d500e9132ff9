#include "easyreg/registration/incidence_correction.hpp"

namespace easyreg {

PointCloud remove_incidence_bias(const IcpTarget& model, PointCloud scene, const Pose& T_camera_model,
                                 const DepthCorrection& c, const SurfaceBiasMap* surface_bias, double max_distance_mm) {
    const bool mapped = surface_bias && surface_bias->mm.size() == model.cloud().size();
    if ((c.incidence_mm == 0.0 && !mapped) || !model.cloud().has_normals()) return scene;
    const Pose T_model_camera = T_camera_model.inverse();
    const auto& normals = model.cloud().normals;
    for (Vec3& p : scene.points) {
        if (!region_contains(c.region, p)) continue;
        const auto hit = model.neighbors().nearest(T_model_camera * p);
        if (hit.index < 0 || hit.distance_sq_mm2 > max_distance_mm * max_distance_mm) continue;
        const auto i = static_cast<std::size_t>(hit.index);
        const Vec3 n_camera = T_camera_model.linear() * normals[i];
        const Vec3 ray = p.normalized();
        const double residual_mm =
            mapped ? surface_bias->mm[i] * surface_bias->weight(i, T_model_camera.linear() * ray) : 0.0;
        p -= ray * (c.incidence_range_mm(n_camera.dot(ray)) + residual_mm);
    }
    return scene;
}

}  // namespace easyreg
