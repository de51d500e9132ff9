#include "easyreg/core/camera_fov.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace easyreg {
namespace {

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    const double c = a.normalized().dot(b.normalized());
    return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

FieldOfView field_of_view(const CameraModel& cam) {
    const int w = cam.width(), h = cam.height();
    const auto& rays = cam.pixel_rays();
    FieldOfView fov;
    double best = -1.0;
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
            if (!cam.pixel_has_ray(u, v)) continue;
            const Eigen::Vector3f& r = rays[static_cast<std::size_t>(v) * w + u];
            const double c = r.z() / r.norm();
            if (c > best) best = c, fov.axis_u = u, fov.axis_v = v;
        }
    if (best < 0) throw std::invalid_argument("camera model has no valid rays");
    auto ray_at = [&](int u, int v) { return rays[static_cast<std::size_t>(v) * w + u]; };
    int u0 = fov.axis_u, u1 = fov.axis_u, v0 = fov.axis_v, v1 = fov.axis_v;
    for (int u = 0; u < w; ++u)
        if (cam.pixel_has_ray(u, fov.axis_v)) u0 = std::min(u0, u), u1 = std::max(u1, u);
    for (int v = 0; v < h; ++v)
        if (cam.pixel_has_ray(fov.axis_u, v)) v0 = std::min(v0, v), v1 = std::max(v1, v);
    fov.horizontal_deg = angle_deg(ray_at(u0, fov.axis_v), ray_at(u1, fov.axis_v));
    fov.vertical_deg = angle_deg(ray_at(fov.axis_u, v0), ray_at(fov.axis_u, v1));
    return fov;
}

}  // namespace easyreg
