#include "easyreg/core/model_box_crop.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace easyreg {

PointCloud crop_to_model_box(const PointCloud& scene, const Aabb& box, const Pose& T_camera_model, double margin) {
    const Pose T_model_camera = T_camera_model.inverse();
    const bool normals = scene.has_normals();
    PointCloud out;
    out.points.reserve(scene.size());
    if (normals) out.normals.reserve(scene.size());
    for (std::size_t i = 0; i < scene.size(); ++i) {
        if (!inside_model_box(T_model_camera * scene.points[i], box, margin)) continue;
        out.points.push_back(scene.points[i]);
        if (normals) out.normals.push_back(scene.normals[i]);
    }
    return out;
}

namespace {

/// Points on every face of the box, camera frame: a face's image is curved by the lens, so its
/// extremes in u and v need not lie at the corners.
std::vector<Vec3> box_surface_samples(const Vec3& lo, const Vec3& hi, const Pose& T_camera_model) {
    constexpr int kPerSide = 6;
    std::vector<Vec3> out;
    out.reserve(6 * kPerSide * kPerSide);
    for (int axis = 0; axis < 3; ++axis)
        for (const double side : {lo[axis], hi[axis]})
            for (int i = 0; i < kPerSide; ++i)
                for (int j = 0; j < kPerSide; ++j) {
                    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
                    Vec3 m;
                    m[axis] = side;
                    m[a] = lo[a] + (hi[a] - lo[a]) * i / (kPerSide - 1);
                    m[b] = lo[b] + (hi[b] - lo[b]) * j / (kPerSide - 1);
                    out.push_back(T_camera_model * m);
                }
    return out;
}

/// Where the correction's inverse puts a corrected point: the measured point it came from.
Vec3 measured_from_corrected(const DepthCorrection& c, const Vec3& corrected) {
    const Vec3 on_ray = c.T_corrected_measured.inverse() * corrected;
    const double r = on_ray.norm();
    return r > 0 ? Vec3(on_ray * ((r + c.range_offset_mm) / r)) : on_ray;
}

}  // namespace

std::optional<PixelWindow> model_box_pixel_window(const CameraModel& camera, const Aabb& box, const Pose& T_camera_model,
                                                  double margin, const DepthCorrection* correction, int pad_px) {
    if (!box.valid()) return std::nullopt;
    const Vec3 lo = box.min - Vec3::Constant(margin), hi = box.max + Vec3::Constant(margin);
    double u_lo = std::numeric_limits<double>::infinity(), v_lo = u_lo, u_hi = -u_lo, v_hi = -u_lo;
    auto include = [&](const Vec3& p_camera) {
        const auto px = p_camera.z() > 0 ? camera.project(p_camera) : std::nullopt;
        if (!px) return false;
        u_lo = std::min(u_lo, px->x()), u_hi = std::max(u_hi, px->x());
        v_lo = std::min(v_lo, px->y()), v_hi = std::max(v_hi, px->y());
        return true;
    };
    // A measured point may be in the box as it is (outside the correction's region) or once
    // corrected: the window covers both.
    for (const Vec3& p : box_surface_samples(lo, hi, T_camera_model))
        if (!include(p) || (correction && !include(measured_from_corrected(*correction, p)))) return std::nullopt;
    PixelWindow w;
    w.u0 = std::max(0, static_cast<int>(std::floor(u_lo)) - pad_px);
    w.v0 = std::max(0, static_cast<int>(std::floor(v_lo)) - pad_px);
    w.u1 = std::min(camera.width(), static_cast<int>(std::ceil(u_hi)) + 1 + pad_px);
    w.v1 = std::min(camera.height(), static_cast<int>(std::ceil(v_hi)) + 1 + pad_px);
    return w;
}

}  // namespace easyreg
