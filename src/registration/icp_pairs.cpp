#include <algorithm>
#include <cmath>

#include "easyreg/core/plane.hpp"
#include "easyreg/core/stats.hpp"
#include "icp_core.hpp"

namespace easyreg {
namespace {

double median_spacing(const PointCloud& cloud, const NearestNeighbors& tree) {
    // A few thousand points give the median to well under 1 %.
    const std::size_t step = std::max<std::size_t>(1, cloud.size() / 2000);
    std::vector<double> d;
    for (std::size_t i = 0; i < cloud.size(); i += step) {
        const auto hits = tree.k_nearest(cloud.points[i], 2);
        if (hits.size() == 2) d.push_back(std::sqrt(hits[1].distance_sq_mm2));
    }
    if (d.empty()) return 0.0;
    return median(std::move(d));
}

void estimate_pca_normals(PointCloud& cloud, const NearestNeighbors& tree, int k) {
    cloud.normals.assign(cloud.size(), Vec3::UnitZ());
    std::vector<int> idx;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const auto hits = tree.k_nearest(cloud.points[i], k);
        if (hits.size() < 3) continue;
        idx.clear();
        for (const auto& h : hits) idx.push_back(h.index);
        cloud.normals[i] = fit_plane(cloud.points, idx).normal;
    }
}

}  // namespace

IcpTarget::IcpTarget(PointCloud target, int normal_neighbors)
    : cloud_(std::move(target)), tree_(cloud_.points) {
    if (cloud_.empty()) throw std::invalid_argument("ICP target is empty");
    if (!cloud_.has_normals()) {
        estimate_pca_normals(cloud_, tree_, std::max(3, normal_neighbors));
        normals_oriented_ = false;  // PCA gives the normal's line, not its side
    }
    spacing_mm_ = median_spacing(cloud_, tree_);
}

void IcpTarget::build_surface_grid(double band_mm, double cell_factor) {
    tree_.build_surface_grid(std::max(0.5, cell_factor * spacing_mm_), band_mm);
}

namespace detail {

IcpSource select_source(const PointCloud& source, int max_points) {
    IcpSource s;
    const std::size_t n = source.size();
    const std::size_t step = (max_points > 0 && n > static_cast<std::size_t>(max_points))
                                 ? (n + max_points - 1) / static_cast<std::size_t>(max_points)
                                 : 1;
    const bool normals = source.has_normals();
    for (std::size_t i = 0; i < n; i += step) {
        s.points.push_back(source.points[i]);
        if (normals) s.normals.push_back(source.normals[i]);
    }
    return s;
}

void find_pairs(const IcpTarget& target, const IcpSource& source, const Pose& T, const IcpParams& p,
                PairSet& out) {
    const int n = static_cast<int>(source.points.size());
    const bool src_normals = !source.normals.empty();
    const double max_d2 = p.max_pair_distance_mm * p.max_pair_distance_mm;
    const double min_cos = std::cos(p.max_normal_angle_deg * M_PI / 180.0);
    const bool check_normals = src_normals && p.max_normal_angle_deg < 180.0;
    const bool oriented = target.normals_oriented();
    const auto& tp = target.cloud().points;
    const auto& tn = target.cloud().normals;
    const Eigen::Matrix3d R = T.linear();
    // Fixed slots keep the parallel search free of locks; compacted afterwards in order,
    // so results do not depend on the thread count.
    auto& slot = out.slot;
    auto& state = out.state;
    auto& nn_res = out.slot_residual;
    slot.resize(static_cast<std::size_t>(n));
    state.assign(static_cast<std::size_t>(n), 0);  // 0 skipped, 1 used, 2 paired
    nn_res.assign(static_cast<std::size_t>(n), p.max_pair_distance_mm);
#pragma omp parallel for schedule(static) if (p.parallel_pairs && n > 400)
    for (int i = 0; i < n; ++i) {
        const Vec3 pt = T * source.points[i];
        Vec3 ns = Vec3::Zero();
        if (src_normals) {
            ns = R * source.normals[i];
            if (p.skip_back_facing_source && ns.dot(pt) >= 0.0) continue;
        }
        state[i] = 1;
        const auto hit = target.neighbors().nearest(pt);
        if (hit.index < 0) continue;
        const Vec3& nt = tn[hit.index];
        const Vec3& q = tp[hit.index];
        const double r = p.metric == IcpMetric::point_to_plane ? nt.dot(pt - q) : std::sqrt(hit.distance_sq_mm2);
        // The energy's residual for every point, paired or not, so it changes continuously
        // when a point crosses the pairing distance.
        nn_res[i] = std::min(std::abs(r), p.max_pair_distance_mm);
        if (hit.distance_sq_mm2 > max_d2) continue;
        if (check_normals) {
            const double c = ns.dot(nt);
            if ((oriented ? c : std::abs(c)) < min_cos) continue;
        }
        IcpPair& pr = slot[i];
        pr.src = source.points[i];
        pr.p = pt;
        pr.q = q;
        pr.n = nt;
        pr.r = r;
        pr.source_index = i;
        state[i] = 2;
    }
    out.pairs.clear();
    out.nn_residuals.clear();
    for (int i = 0; i < n; ++i) {
        if (state[i] == 0) continue;
        out.nn_residuals.push_back(nn_res[i]);
        if (state[i] == 2) out.pairs.push_back(slot[i]);
    }
}

double icp_energy(const PairSet& set, const IcpParams& p, double nu) {
    double e = 0.0;
    switch (p.loss) {
        case IcpLoss::l2:
            for (double r : set.nn_residuals) e += r * r;
            break;
        case IcpLoss::welsch:
            for (double r : set.nn_residuals) e += 1.0 - std::exp(-r * r / (2.0 * nu * nu));
            break;
        case IcpLoss::sparse_lp:
            for (double r : set.nn_residuals) e += std::pow(r, p.sparse_p);
            break;
    }
    return e;
}

}  // namespace detail
}  // namespace easyreg
