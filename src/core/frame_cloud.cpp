#include "easyreg/core/frame_cloud.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace easyreg {
namespace {

struct GridPoint {
    Vec3 p;
    double depth = 0.0;
    bool ok = false;
};

GridPoint grid_point(const Frame& frame, const CameraModel& camera, const FrameCloudParams& prm,
                     int u, int v) {
    GridPoint g;
    if (u < 0 || v < 0 || u >= frame.width || v >= frame.height) return g;
    const std::size_t i = static_cast<std::size_t>(v) * frame.width + u;
    const std::uint16_t d = frame.depth_mm[i];
    if (!is_valid_depth(d) || d < prm.min_depth_mm || d > prm.max_depth_mm) return g;
    const Eigen::Vector3f& r = camera.pixel_rays()[i];
    if (!(r.z() > 0.0f)) return g;
    g.depth = d;
    g.p = r.cast<double>() * static_cast<double>(d);
    g.ok = true;
    return g;
}

// Central difference where both neighbours are on the same surface, one-sided otherwise.
bool tangent(const GridPoint& c, const GridPoint& a, const GridPoint& b, double edge_frac,
             Vec3& t) {
    auto same = [&](const GridPoint& n) {
        return n.ok && std::abs(n.depth - c.depth) <= edge_frac * c.depth;
    };
    const bool sa = same(a), sb = same(b);
    if (sa && sb) t = b.p - a.p;
    else if (sb) t = b.p - c.p;
    else if (sa) t = c.p - a.p;
    else return false;
    return true;
}

}  // namespace

FrameCloud frame_to_cloud(const Frame& frame, const CameraModel& camera,
                          const FrameCloudParams& prm) {
    if (!frame.consistent()) throw std::invalid_argument("frame arrays do not match its size");
    if (frame.width != camera.width() || frame.height != camera.height())
        throw std::invalid_argument("frame is " + std::to_string(frame.width) + "x" +
                                    std::to_string(frame.height) + " but the camera model is " +
                                    std::to_string(camera.width()) + "x" +
                                    std::to_string(camera.height()));
    if (prm.pixel_stride < 1) throw std::invalid_argument("pixel_stride must be >= 1");
    if (prm.normal_step_px < 0) throw std::invalid_argument("normal_step_px must be >= 0");

    FrameCloud out;
    const int s = prm.pixel_stride;
    const int n = prm.normal_step_px > 0 ? prm.normal_step_px : s;
    const std::size_t expect = frame.pixel_count() / (static_cast<std::size_t>(s) * s);
    out.cloud.points.reserve(expect);
    out.pixels.reserve(expect);
    if (prm.compute_normals) out.cloud.normals.reserve(expect);

    // The window's first pixel on the whole frame's stride grid.
    auto first_on_grid = [s](int from) { return (std::max(0, from) + s - 1) / s * s; };
    const PixelWindow w = prm.window.value_or(PixelWindow{0, 0, frame.width, frame.height});
    const int u_end = std::min(w.u1, frame.width), v_end = std::min(w.v1, frame.height);
    for (int v = first_on_grid(w.v0); v < v_end; v += s) {
        for (int u = first_on_grid(w.u0); u < u_end; u += s) {
            const GridPoint c = grid_point(frame, camera, prm, u, v);
            if (!c.ok || !region_contains(prm.region, c.p)) continue;
            if (prm.compute_normals) {
                Vec3 tu, tv;
                if (!tangent(c, grid_point(frame, camera, prm, u - n, v),
                             grid_point(frame, camera, prm, u + n, v), prm.edge_depth_fraction,
                             tu) ||
                    !tangent(c, grid_point(frame, camera, prm, u, v - n),
                             grid_point(frame, camera, prm, u, v + n), prm.edge_depth_fraction,
                             tv))
                    continue;
                Vec3 n = tu.cross(tv);
                const double len = n.norm();
                if (!(len > 0.0)) continue;
                n /= len;
                if (n.dot(c.p) > 0.0) n = -n;  // towards the camera at the origin
                out.cloud.normals.push_back(n);
            }
            out.cloud.points.push_back(c.p);
            out.pixels.emplace_back(u, v);
        }
    }
    return out;
}

}  // namespace easyreg
