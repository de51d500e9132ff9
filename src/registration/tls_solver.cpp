#include "easyreg/registration/tls_solver.hpp"
#include "easyreg/core/rigid_fit.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>

#include "easyreg/registration/max_clique.hpp"

namespace easyreg {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double w_of(const std::vector<double>& w, std::size_t i) { return w.empty() ? 1.0 : w[i]; }

// Pairwise consistency graph. Without scale, two correspondences agree when the distance
// between their scene points matches the distance between their model points (rigid motion
// preserves lengths) within 2ε. With scale, the length ratio must agree with the TLS scale.
Graph consistency_graph(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                        const std::vector<double>& weights, const TlsSolverParams& p,
                        double& scale, TlsTimings& timings) {
    const int n = static_cast<int>(src.size());
    const double bound = 2.0 * p.noise_bound_mm;
    Graph g(n);
    if (!p.estimate_scale) {
        const auto t0 = Clock::now();
        scale = 1.0;
        // n²/2 length comparisons dominate the solver: a flat float loop the compiler
        // vectorises (lengths of a few hundred mm keep float's 1e-4 mm resolution).
        std::vector<float> sx(n), sy(n), sz(n), dx(n), dy(n), dz(n);
        for (int i = 0; i < n; ++i) {
            sx[i] = static_cast<float>(src[i].x());
            sy[i] = static_cast<float>(src[i].y());
            sz[i] = static_cast<float>(src[i].z());
            dx[i] = static_cast<float>(dst[i].x());
            dy[i] = static_cast<float>(dst[i].y());
            dz[i] = static_cast<float>(dst[i].z());
        }
        const float limit = static_cast<float>(bound * std::sqrt(p.cbar2));
        std::vector<unsigned char> agree(n);
        for (int i = 0; i < n; ++i) {
            const float ax = sx[i], ay = sy[i], az = sz[i], bx = dx[i], by = dy[i], bz = dz[i];
            for (int j = i + 1; j < n; ++j) {
                const float px = ax - sx[j], py = ay - sy[j], pz = az - sz[j];
                const float qx = bx - dx[j], qy = by - dy[j], qz = bz - dz[j];
                const float lp = std::sqrt(px * px + py * py + pz * pz);
                const float lq = std::sqrt(qx * qx + qy * qy + qz * qz);
                agree[j] = std::abs(lq - lp) <= limit;
            }
            for (int j = i + 1; j < n; ++j)
                if (agree[j]) g.add_edge(i, j);
        }
        timings.graph_ms = ms_since(t0);
        return g;
    }
    const auto t0 = Clock::now();
    std::vector<double> ratio, range, weight;
    std::vector<std::pair<int, int>> pairs;
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            const double lp = (src[i] - src[j]).norm();
            if (lp < 1e-12) continue;
            ratio.push_back((dst[i] - dst[j]).norm() / lp);
            range.push_back(bound / lp);
            weight.push_back(w_of(weights, i) * w_of(weights, j));
            pairs.emplace_back(i, j);
        }
    const ScalarTlsResult s = tls_scalar(ratio, range, weight, p.cbar2);
    scale = s.value;
    timings.scale_ms = ms_since(t0);
    const auto t1 = Clock::now();
    for (int k : s.inliers) g.add_edge(pairs[k].first, pairs[k].second);
    timings.graph_ms = ms_since(t1);
    return g;
}


}  // namespace

TlsSolution solve_tls(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                      const std::vector<double>& weights, const TlsSolverParams& p) {
    const auto t_start = Clock::now();
    TlsSolution out;
    const int n = static_cast<int>(src.size());
    if (src.size() != dst.size() || (!weights.empty() && weights.size() != src.size())) {
        out.reason = "src, dst and weights differ in size";
        return out;
    }
    if (n < p.min_clique_size) {
        out.reason = "only " + std::to_string(n) + " correspondences (need " + std::to_string(p.min_clique_size) + ")";
        return out;
    }

    double scale = 1.0;
    const Graph g = consistency_graph(src, dst, weights, p, scale, out.timings);
    out.scale = scale;

    auto t0 = Clock::now();
    const MaxCliqueResult mc = max_clique(g, p.clique_time_budget_ms, p.clique_node_budget);
    out.timings.clique_ms = ms_since(t0);
    out.clique = mc.vertices;
    out.clique_exact = mc.exact;
    const int k = static_cast<int>(out.clique.size());
    if (k < p.min_clique_size) {
        out.reason = "largest set of mutually consistent correspondences has " + std::to_string(k) +
                     " (need " + std::to_string(p.min_clique_size) + ")";
        out.timings.total_ms = ms_since(t_start);
        return out;
    }
    const double density = 2.0 * static_cast<double>(g.edge_count()) / (static_cast<double>(n) * (n - 1));
    // The estimate is asymptotic; below ~50 correspondences it says nothing useful.
    if (n >= 50 && density > 0.0 && density < 0.5) {
        const double chance = 2.0 * std::log(static_cast<double>(n)) / std::log(1.0 / density);
        if (k < chance + p.chance_clique_margin) {
            out.reason = "the largest consistent set (" + std::to_string(k) +
                         ") is no larger than chance gives at this graph density (" +
                         std::to_string(static_cast<int>(std::ceil(chance))) + ")";
            out.timings.total_ms = ms_since(t_start);
            return out;
        }
    }

    // Rotation from the translation-invariant measurements between clique members.
    t0 = Clock::now();
    const std::size_t pairs = static_cast<std::size_t>(k) * (k - 1) / 2;
    const std::size_t step = std::max<std::size_t>(1, (pairs + p.max_rotation_measurements - 1) / p.max_rotation_measurements);
    std::vector<Vec3> a, b;
    std::vector<double> w;
    std::size_t idx = 0;
    for (int x = 0; x < k; ++x)
        for (int y = x + 1; y < k; ++y, ++idx) {
            if (idx % step) continue;
            const int i = out.clique[x], j = out.clique[y];
            a.push_back(scale * (src[j] - src[i]));
            b.push_back(dst[j] - dst[i]);
            w.push_back(w_of(weights, i) * w_of(weights, j));
        }
    const Eigen::Matrix3d R = gnc_tls_rotation(a, b, w, 2.0 * p.noise_bound_mm, p);
    out.timings.rotation_ms = ms_since(t0);

    // Translation, one component at a time, over the clique.
    t0 = Clock::now();
    Vec3 t;
    std::vector<int> votes(k, 0);
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<double> x(k), r(k, p.noise_bound_mm), wt(k);
        for (int m = 0; m < k; ++m) {
            const int i = out.clique[m];
            x[m] = dst[i][axis] - (scale * (R * src[i]))[axis];
            wt[m] = w_of(weights, i);
        }
        const ScalarTlsResult res = tls_scalar(x, r, wt, p.cbar2);
        t[axis] = res.value;
        for (int m : res.inliers) ++votes[m];
    }
    out.timings.translation_ms = ms_since(t0);
    for (int m = 0; m < k; ++m)
        if (votes[m] == 3) out.inliers.push_back(out.clique[m]);
    out.T_dst_src.linear() = R;
    out.T_dst_src.translation() = t;
    out.timings.total_ms = ms_since(t_start);

    if (static_cast<int>(out.inliers.size()) < p.min_inliers) {
        out.reason = "the pose explains only " + std::to_string(out.inliers.size()) + " correspondences";
        return out;
    }
    const SpreadRatios spread = spread_ratios(src, out.inliers);  // of the inlier model points
    if (spread.line < p.min_collinearity_ratio) {
        out.reason = "inliers are nearly collinear: rotation about their line is undetermined";
        return out;
    }
    if (spread.plane < p.min_planarity_ratio) {
        out.reason = "inliers are nearly coplanar";
        return out;
    }
    out.valid = true;
    return out;
}

}  // namespace easyreg
