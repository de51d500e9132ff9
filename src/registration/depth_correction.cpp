#include "easyreg/registration/depth_correction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "easyreg/core/plane.hpp"
#include "easyreg/core/stats.hpp"
#include "easyreg/registration/nearest_neighbors.hpp"
#include "easyreg/core/rigid_fit.hpp"

namespace easyreg {

namespace {

/// The correction taking measured points onto their tool points: R, t (centroids + SVD, det
/// fix), or t alone.
Pose correction_from_pairs(const std::vector<Vec3>& measured, const std::vector<Vec3>& tool, bool fit_rotation) {
    if (fit_rotation) return rigid_fit(measured, tool);
    Vec3 shift = Vec3::Zero();
    for (std::size_t i = 0; i < measured.size(); ++i) shift += tool[i] - measured[i];
    Pose T = Pose::Identity();
    T.translation() = shift / static_cast<double>(measured.size());
    return T;
}

void require_spread_pairs(const std::vector<Vec3>& points) {
    if (points.size() < 3 || spread_ratios(points).line < 0.05)
        throw std::invalid_argument("depth correction: " + std::to_string(points.size()) +
                                    " tool points pair with the measured surface; need at least 3, not on one line");
}

/// |cos| between the ray `ray_unit` and the normal of the measured surface around pixel
/// (u0, v0): a plane through the 9x9 window's points within 15 mm of `range_mm` (so a depth
/// edge does not tilt it). 0 (unknown) when fewer than 20 points remain or the ray runs
/// along the plane. (The plane's crossing is not used as the range: on a convex patch the
/// plane lies behind the surface, +1 mm on the simulated spine.)
double window_cos_incidence(const Frame& frame, const CameraModel& camera, int u0, int v0, double range_mm,
                            const Vec3& ray_unit) {
    std::vector<Vec3> pts;
    const auto& rays = camera.pixel_rays();
    for (int v = std::max(0, v0 - 4); v <= std::min(frame.height - 1, v0 + 4); ++v)
        for (int u = std::max(0, u0 - 4); u <= std::min(frame.width - 1, u0 + 4); ++u) {
            const std::uint16_t d = frame.depth_at(u, v);
            const Vec3 ray = rays[static_cast<std::size_t>(v) * frame.width + u].cast<double>();
            if (is_valid_depth(d) && ray.z() > 0 && std::abs(d - range_mm) <= 15.0) pts.push_back(ray * d);
        }
    if (pts.size() < 20) return 0.0;
    const double cos_incidence = std::abs(fit_plane(pts).normal.dot(ray_unit));
    return cos_incidence < 0.1 ? 0.0 : cos_incidence;  // < 0.1: the ray runs along the plane
}

/// DepthCorrection::incidence_factor, 0 where the tilt is unknown (cos 0).
double incidence_x(double cos_incidence) {
    return cos_incidence > 0 ? DepthCorrection::incidence_factor(cos_incidence) : 0.0;
}

/// Range error = offset + incidence_mm · x, x = 1/cos θ − 1, by iteratively reweighted least
/// squares (Huber, scale from the residuals' MAD): a few pairs traced off the surface must
/// not tilt the line.
std::pair<double, double> robust_line(const std::vector<double>& x, const std::vector<double>& e) {
    std::vector<double> w(x.size(), 1.0);
    double a = median(e), b = 0.0;
    for (int it = 0; it < 20; ++it) {
        double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (std::size_t i = 0; i < x.size(); ++i) {
            sw += w[i], sx += w[i] * x[i], sy += w[i] * e[i];
            sxx += w[i] * x[i] * x[i], sxy += w[i] * x[i] * e[i];
        }
        const double det = sw * sxx - sx * sx;
        if (!(std::abs(det) > 1e-12)) break;
        b = (sw * sxy - sx * sy) / det;
        a = (sy - b * sx) / sw;
        std::vector<double> r;
        for (std::size_t i = 0; i < x.size(); ++i) r.push_back(std::abs(e[i] - a - b * x[i]));
        const double k = 1.345 * std::max(1.4826 * median(r), 0.1);
        for (std::size_t i = 0; i < x.size(); ++i) w[i] = r[i] <= k ? 1.0 : k / r[i];
    }
    return {a, b};
}

}  // namespace

namespace {

/// The point of the measured surface under `x`: its foot on the plane through the nearest
/// measured points (PCA), so the answer does not depend on where the sensor's samples fell.
/// Falls back to the nearest sample where the neighbourhood is degenerate.
struct SurfaceFoot {
    Vec3 foot;
    double distance = 0.0;  ///< |x − foot|
    bool found = false;
};
SurfaceFoot surface_foot(const NearestNeighbors& nn, const std::vector<Vec3>& pts, const Vec3& x, double max_d) {
    SurfaceFoot f;
    const auto hits = nn.k_nearest(x, 8);
    if (hits.empty() || hits.front().distance_sq_mm2 > max_d * max_d) return f;
    f.found = true;
    f.foot = pts[hits.front().index];
    if (hits.size() >= 3) {
        std::vector<int> idx;
        for (const auto& h : hits) idx.push_back(h.index);
        const SpreadRatios s = spread_ratios(pts, idx);
        if (s.plane < 0.5 * s.line) {  // λ₀ < λ₁ / 4: a surface, not a blob or a line
            const Plane plane = fit_plane(pts, idx);
            f.foot = x - plane.normal * plane.distance(x);
        }
    }
    f.distance = (x - f.foot).norm();
    return f;
}

}  // namespace

PointErrors tool_point_errors(const PointCloud& cloud, const std::vector<Vec3>& tool, double max_d) {
    PointErrors e;
    if (cloud.empty()) return e;
    const NearestNeighbors nn(cloud.points);
    for (const auto& L : tool) {
        const SurfaceFoot f = surface_foot(nn, cloud.points, L, max_d);
        if (f.found) e.distance_mm.push_back(f.distance);
    }
    return e;
}

DepthCorrectionFit fit_depth_correction(const PointCloud& measured, const std::vector<Vec3>& tool_all,
                                        const Region& region, const DepthCorrectionParams& p) {
    PointCloud inside;
    for (const auto& x : measured.points)
        if (region_contains(region, x)) inside.points.push_back(x);
    std::vector<Vec3> tool;
    for (const auto& L : tool_all)
        if (region_contains(region, L)) tool.push_back(L);
    DepthCorrectionFit fit;
    fit.tool_points = static_cast<int>(tool.size());
    if (inside.empty()) throw std::invalid_argument("depth correction: no measured points inside the region");
    const NearestNeighbors nn(inside.points);
    Pose T = Pose::Identity();  // T_corrected_measured
    for (int it = 0; it < std::max(1, p.iterations); ++it) {
        // Pair each L_i with the measured point nearest to it once corrected by the current T.
        std::vector<Vec3> from, to;
        const Pose T_inv = T.inverse();
        for (const auto& L : tool) {
            const SurfaceFoot f = surface_foot(nn, inside.points, T_inv * L, p.max_pair_distance_mm);
            if (!f.found) continue;
            from.push_back(f.foot);
            to.push_back(L);
        }
        fit.paired = static_cast<int>(from.size());
        require_spread_pairs(from);
        const Pose T_new = correction_from_pairs(from, to, p.fit_rotation);
        // Stop when no paired point moved more than the convergence distance.
        double moved = 0.0;
        for (const auto& x : from) moved = std::max(moved, (T_new * x - T * x).norm());
        T = T_new;
        if (moved < p.convergence_mm) break;
    }
    fit.correction.T_corrected_measured = T;
    fit.correction.region = region;
    fit.before = tool_point_errors(inside, tool, p.max_pair_distance_mm);
    fit.after = tool_point_errors(transformed(inside, T), tool, p.max_pair_distance_mm);
    const double b = fit.before.median_mm();
    fit.reduction = b > 0 ? 1.0 - fit.after.median_mm() / b : 0.0;
    return fit;
}

RayPairs pair_tool_points_along_rays(const Frame& frame, const CameraModel& camera,
                                     const std::vector<Vec3>& tool_camera, const Region& region,
                                     double max_pair_distance_mm) {
    if (!frame.consistent() || frame.width != camera.width() || frame.height != camera.height())
        throw std::invalid_argument("depth correction: the frame does not match the camera model");
    // ToF errs along each pixel's ray, so each tool point is paired with what the sensor
    // measured on its own ray (the median range of a 5x5 pixel window, against the noise).
    RayPairs pairs;
    auto& [measured, tool, cos_incidence] = pairs;
    for (const Vec3& L : tool_camera) {
        if (!region_contains(region, L)) continue;
        const auto px = camera.project(L);
        if (!px) continue;
        const int u0 = static_cast<int>(std::lround(px->x())), v0 = static_cast<int>(std::lround(px->y()));
        std::vector<double> ranges;
        for (int v = std::max(0, v0 - 2); v <= std::min(frame.height - 1, v0 + 2); ++v)
            for (int u = std::max(0, u0 - 2); u <= std::min(frame.width - 1, u0 + 2); ++u)
                if (const std::uint16_t d = frame.depth_at(u, v); is_valid_depth(d)) ranges.push_back(d);
        if (ranges.size() < 5) continue;
        const double range_mm = median(ranges);
        const Vec3 m = L.normalized() * range_mm;
        if ((m - L).norm() > max_pair_distance_mm) continue;  // traced off the surface
        measured.push_back(m);
        tool.push_back(L);
        cos_incidence.push_back(window_cos_incidence(frame, camera, u0, v0, range_mm, L.normalized()));
    }
    // A point traced behind a nearer surface sees another range on its ray: keep the pairs
    // whose range error agrees within 3 mm with the others' at the same tilt (a robust line
    // of range error over 1/cos θ − 1, so a bias that grows with tilt keeps its tilted pairs).
    if (!tool.empty()) {
        std::vector<double> dev, x;
        for (std::size_t i = 0; i < tool.size(); ++i) {
            dev.push_back(measured[i].norm() - tool[i].norm());
            x.push_back(incidence_x(cos_incidence[i]));
        }
        const auto [a, b] = robust_line(x, dev);
        std::size_t k = 0;
        for (std::size_t i = 0; i < tool.size(); ++i)
            if (std::abs(dev[i] - a - b * x[i]) <= 3.0)
                measured[k] = measured[i], tool[k] = tool[i], cos_incidence[k] = cos_incidence[i], ++k;
        measured.resize(k);
        tool.resize(k);
        cos_incidence.resize(k);
    }
    return pairs;
}

namespace {

/// The incidence term beside the offset, where the pairs see enough different tilts.
void fit_incidence_term(const std::vector<double>& range_error, const std::vector<double>& cos_incidence,
                        const DepthCorrectionParams& p, DepthCorrection& c) {
    std::vector<double> x, e;
    for (std::size_t i = 0; i < range_error.size(); ++i)
        if (cos_incidence[i] >= p.min_incidence_fit_cos) {
            x.push_back(incidence_x(cos_incidence[i]));
            e.push_back(range_error[i]);
        }
    if (static_cast<int>(x.size()) < p.min_incidence_pairs) return;
    double mean = 0, var = 0;
    for (double v : x) mean += v / x.size();
    for (double v : x) var += (v - mean) * (v - mean) / x.size();
    if (std::sqrt(var) < p.min_incidence_spread) return;
    const auto [offset, incidence] = robust_line(x, e);
    c.range_offset_mm = offset;
    c.incidence_mm = incidence;
}

}  // namespace

DepthCorrectionFit fit_depth_correction_along_rays(const Frame& frame, const CameraModel& camera,
                                                 const std::vector<Vec3>& tool_camera, const Region& region,
                                                 const DepthCorrectionParams& p) {
    const RayPairs pairs = pair_tool_points_along_rays(frame, camera, tool_camera, region, p.max_pair_distance_mm);
    const auto& [measured, tool, cos_incidence] = pairs;
    DepthCorrectionFit fit;
    fit.tool_points = static_cast<int>(tool_camera.size());
    fit.paired = static_cast<int>(tool.size());
    require_spread_pairs(tool);
    DepthCorrection c;
    c.region = region;
    if (p.fit_range_offset) {
        std::vector<double> range_error;
        for (std::size_t i = 0; i < tool.size(); ++i) range_error.push_back(measured[i].norm() - tool[i].norm());
        c.range_offset_mm = median(range_error);
        if (p.fit_incidence) fit_incidence_term(range_error, cos_incidence, p, c);
    }
    // Each measured point less its along-ray error at its own tilt: what (R, t) is fitted on.
    // Structured bindings are named through init-captures: clang before 16 cannot capture them.
    const auto along_ray = [&, &measured = measured, &cos_incidence = cos_incidence](std::size_t i) {
        const Vec3& m = measured[i];
        const double extra_mm = c.incidence_mm * incidence_x(cos_incidence[i]);
        return Vec3(c.apply(m) - c.T_corrected_measured.linear() * (m.normalized() * extra_mm));
    };
    // (R, t) from the pairs the incidence term was fitted on where there are enough: a grazing
    // pair's window median under-reads the term extrapolated to its tilt, and their mean pulled
    // t 2.2 mm along the rays on a vertebra close up (docs/tracking.md).
    std::vector<Vec3> on_rays, on_tool;
    const auto fitted_on = [&, &cos_incidence = cos_incidence](std::size_t i) {
        return cos_incidence[i] >= p.min_incidence_fit_cos;
    };
    std::size_t facing = 0;
    for (std::size_t i = 0; i < measured.size(); ++i) facing += fitted_on(i);
    const bool facing_only = p.fit_incidence && static_cast<int>(facing) >= p.min_incidence_pairs;
    for (std::size_t i = 0; i < measured.size(); ++i)
        if (!facing_only || fitted_on(i)) {
            on_rays.push_back(along_ray(i));  // T is identity so far
            on_tool.push_back(tool[i]);
        }
    if (facing_only && p.fit_rotation) require_spread_pairs(on_tool);
    c.T_corrected_measured = correction_from_pairs(on_rays, on_tool, p.fit_rotation);
    for (std::size_t i = 0; i < tool.size(); ++i) {
        fit.before.distance_mm.push_back((measured[i] - tool[i]).norm());
        fit.after.distance_mm.push_back((along_ray(i) - tool[i]).norm());
        // Grazing pairs' window medians mix in the less tilted surface around them (why the
        // incidence fit leaves them out): their residual is the pairing's error, not the bias.
        if (cos_incidence[i] < p.min_incidence_fit_cos) continue;
        fit.residual_at.push_back(tool[i]);
        fit.residual_mm.push_back((along_ray(i) - tool[i]).dot(tool[i].normalized()));
    }
    fit.correction = c;
    const double b = fit.before.median_mm();
    fit.reduction = b > 0 ? 1.0 - fit.after.median_mm() / b : 0.0;
    return fit;
}

}  // namespace easyreg
