#include "easyreg/core/depth_accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>

#include "easyreg/core/plane.hpp"
#include "easyreg/core/stats.hpp"

namespace easyreg {
namespace {

/// 4-connected components of the bright pixels; labels -1 elsewhere.
std::vector<std::vector<int>> bright_regions(const Frame& f, double min_ab, int min_pixels) {
    const int W = f.width, H = f.height;
    std::vector<int> label(f.pixel_count(), -1);
    std::vector<std::vector<int>> regions;
    for (int start = 0; start < W * H; ++start) {
        if (label[start] != -1 || f.active_brightness[start] < min_ab || !is_valid_depth(f.depth_mm[start])) continue;
        std::vector<int> region;
        std::deque<int> todo{start};
        label[start] = static_cast<int>(regions.size());
        while (!todo.empty()) {
            const int i = todo.front();
            todo.pop_front();
            region.push_back(i);
            const int u = i % W, v = i / W;
            for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                const int uu = u + du, vv = v + dv;
                if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
                const int j = vv * W + uu;
                if (label[j] != -1 || f.active_brightness[j] < min_ab || !is_valid_depth(f.depth_mm[j])) continue;
                label[j] = label[start];
                todo.push_back(j);
            }
        }
        if (static_cast<int>(region.size()) >= min_pixels) regions.push_back(std::move(region));
        else for (int i : region) label[i] = -2;  // a glint: neither tape nor surface
    }
    return regions;
}

}  // namespace

std::vector<PatchAccuracy> evaluate_depth_accuracy(const Frame& f, const CameraModel& camera, const DepthAccuracyParams& p) {
    std::vector<PatchAccuracy> out;
    if (!f.consistent() || f.width != camera.width() || f.height != camera.height()) return out;
    const int W = f.width, H = f.height;
    auto point = [&](int i) -> std::optional<Vec3> {
        if (!is_valid_depth(f.depth_mm[i])) return std::nullopt;
        const auto r = camera.ray(i % W, i / W);
        if (!r) return std::nullopt;
        return *r * static_cast<double>(f.depth_mm[i]);
    };
    const auto regions = bright_regions(f, p.tape_min_ab, p.min_tape_pixels);
    // Tape and its guard ring are not surface: mark every pixel within guard_pixels of any tape.
    std::vector<char> excluded(f.pixel_count(), 0);
    for (int i = 0; i < W * H; ++i) {
        if (f.active_brightness[i] < p.tape_min_ab) continue;
        const int u = i % W, v = i / W;
        for (int dv = -p.guard_pixels; dv <= p.guard_pixels; ++dv)
            for (int du = -p.guard_pixels; du <= p.guard_pixels; ++du) {
                const int uu = u + du, vv = v + dv;
                if (uu >= 0 && vv >= 0 && uu < W && vv < H) excluded[vv * W + uu] = 1;
            }
    }
    for (const auto& region : regions) {
        std::vector<Vec3> tape;
        for (int i : region)
            if (auto q = point(i)) tape.push_back(*q);
        if (static_cast<int>(tape.size()) < p.min_tape_pixels) continue;
        PatchAccuracy a;
        a.tape_pixels = static_cast<int>(tape.size());
        for (const auto& q : tape) a.centre_mm += q;
        a.centre_mm /= static_cast<double>(tape.size());
        const Plane plane = fit_plane(tape);
        double patch_radius = 0.0;  // the tape's extent about its centre, in its plane
        for (const auto& q : tape) patch_radius = std::max(patch_radius, (q - a.centre_mm).norm());
        double ss = 0;
        for (const auto& q : tape) ss += plane.distance(q) * plane.distance(q);
        a.plane_rmse_mm = std::sqrt(ss / static_cast<double>(tape.size()));
        if (a.plane_rmse_mm > p.max_plane_rmse_mm) continue;
        // Signed so that > 0 means the surface reads farther than the reference.
        const double sign = plane.normal.dot(a.centre_mm) > 0 ? 1.0 : -1.0;
        const auto centre_px = camera.project(a.centre_mm);
        if (!centre_px) continue;
        // Pixels near the patch in the image first (cheap), then the 3-D radius test.
        const double reach_mm = patch_radius + p.radius_mm;
        const double px_radius = 3.0 * reach_mm;  // generous: fewer than 3 pixels per mm at AHAT range
        const int u0 = std::max(0, static_cast<int>(centre_px->x() - px_radius));
        const int u1 = std::min(W - 1, static_cast<int>(centre_px->x() + px_radius));
        const int v0 = std::max(0, static_cast<int>(centre_px->y() - px_radius));
        const int v1 = std::min(H - 1, static_cast<int>(centre_px->y() + px_radius));
        for (int v = v0; v <= v1; ++v)
            for (int u = u0; u <= u1; ++u) {
                const int i = v * W + u;
                if (excluded[i]) continue;
                const auto q = point(i);
                if (!q) continue;
                // Within `radius_mm` of the tape's edge, measured in the reference plane.
                const double d = plane.distance(*q);
                const Vec3 in_plane = *q - d * plane.normal;
                if ((in_plane - a.centre_mm).norm() > reach_mm) continue;
                a.delta_mm.push_back(sign * d);
            }
        if (a.delta_mm.empty()) continue;
        a.median_mm = median(a.delta_mm);
        a.q1_mm = quantile(a.delta_mm, 0.25);
        a.q3_mm = quantile(a.delta_mm, 0.75);
        double sum = 0;
        for (double d : a.delta_mm) sum += d;
        a.mean_mm = sum / static_cast<double>(a.delta_mm.size());
        out.push_back(std::move(a));
    }
    return out;
}

}  // namespace easyreg
