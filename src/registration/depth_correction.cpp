#include "easyreg/depth_correction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "easyreg/plane.hpp"
#include "easyreg/registration/nearest_neighbors.hpp"
#include "easyreg/rigid_fit.hpp"

namespace easyreg {

PointCloud apply_depth_correction(const DepthCorrection& c, const PointCloud& measured) {
    PointCloud out = measured;
    const bool normals = measured.has_normals();
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (!region_contains(c.region, measured.points[i])) continue;
        out.points[i] = c.T_corrected_measured * measured.points[i];
        if (normals) out.normals[i] = c.T_corrected_measured.linear() * measured.normals[i];
    }
    return out;
}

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

double PointErrors::median_mm() const {
    if (distance_mm.empty()) return 0.0;
    std::vector<double> d = distance_mm;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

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
        if (from.size() < 3 || spread_ratios(from).line < 0.05)
            throw std::invalid_argument("depth correction: " + std::to_string(from.size()) +
                                        " tool points pair with the measured surface; need at least 3, not on one line");
        Pose T_new = Pose::Identity();
        if (p.fit_rotation) {
            T_new = rigid_fit(from, to);
        } else {
            Vec3 shift = Vec3::Zero();
            for (std::size_t i = 0; i < from.size(); ++i) shift += to[i] - from[i];
            T_new.translation() = shift / static_cast<double>(from.size());
        }
        // Stop when no paired point moved more than the convergence distance.
        double moved = 0.0;
        for (const auto& x : from) moved = std::max(moved, (T_new * x - T * x).norm());
        T = T_new;
        if (moved < p.convergence_mm) break;
    }
    fit.correction = {T, region};
    fit.before = tool_point_errors(inside, tool, p.max_pair_distance_mm);
    fit.after = tool_point_errors(transformed(inside, T), tool, p.max_pair_distance_mm);
    const double b = fit.before.median_mm();
    fit.reduction = b > 0 ? 1.0 - fit.after.median_mm() / b : 0.0;
    return fit;
}

}  // namespace easyreg
