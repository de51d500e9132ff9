// FPFH (Rusu et al. 2009) in PCL's exact variant, so model and scene descriptors keep meaning
// what they meant when PCL computed them: the pair features of pcl::computePairFeatures, 11
// bins per angle, SPFH increments of 100 / (neighbours − 1), the keypoint's own SPFH left out
// of its weighted sum, weights 1 / squared distance, each third normalised to 100.
//
// Why our own: PCL's estimator radius-searches every neighbourhood twice and gathers the SPFH
// points through a std::set on one thread, and its pair features call acos twice per pair to
// compare two cosines. Here every neighbourhood is found once on a grid, each pair's features
// are computed once for both of its points, all in parallel, and only the points a keypoint's
// support touches get an SPFH.
#include "easyreg/registration/features.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace easyreg {
namespace {

using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;
constexpr int kBins = 11;

// Points binned into cubes of the search radius over their bounding box: a radius query visits
// the 27 cubes around it.
class RadiusGrid {
public:
    /// Only points with `use[i]` are ever found.
    RadiusGrid(const std::vector<Vec3f>& points, const std::vector<char>& use, float radius)
        : points_(points), radius_(radius) {
        lo_ = Vec3f::Constant(std::numeric_limits<float>::max());
        Vec3f hi = -lo_;
        for (std::size_t i = 0; i < points.size(); ++i)
            if (use[i]) {
                lo_ = lo_.cwiseMin(points[i]);
                hi = hi.cwiseMax(points[i]);
            }
        if (!(lo_.array() <= hi.array()).all()) return;  // no usable point
        for (int a = 0; a < 3; ++a) {
            const double cells = std::floor((double(hi[a]) - lo_[a]) / radius_) + 1.0;
            if (!(cells < 1e6)) throw std::invalid_argument("fpfh: the cloud spans too many support radii");
            dims_[a] = static_cast<int>(cells);
        }
        if (double(dims_[0]) * dims_[1] * dims_[2] > 5e7)
            throw std::invalid_argument("fpfh: the cloud spans too many support radii");
        start_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
        std::vector<std::uint32_t> cell_of(points.size());
        for (std::size_t i = 0; i < points.size(); ++i)
            if (use[i]) ++start_[(cell_of[i] = linear(cell(points[i]))) + 1];
        for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
        order_.resize(start_.back());
        std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
        for (std::size_t i = 0; i < points.size(); ++i)
            if (use[i]) order_[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }

    // Neighbours within the radius (strictly, as FLANN's radius search), the query included,
    // sorted by index.
    void query(const Vec3f& q, std::vector<std::uint32_t>& idx, std::vector<float>& dist_sq) const {
        idx.clear();
        dist_sq.clear();
        if (order_.empty()) return;
        const std::array<int, 3> c = cell(q);
        const float r2 = radius_ * radius_;
        hits_.clear();
        for (int x = std::max(c[0] - 1, 0); x <= std::min(c[0] + 1, dims_[0] - 1); ++x)
            for (int y = std::max(c[1] - 1, 0); y <= std::min(c[1] + 1, dims_[1] - 1); ++y)
                for (int z = std::max(c[2] - 1, 0); z <= std::min(c[2] + 1, dims_[2] - 1); ++z) {
                    const std::uint32_t l = linear({x, y, z});
                    for (std::uint32_t k = start_[l]; k < start_[l + 1]; ++k) {
                        const std::uint32_t j = order_[k];
                        const float d2 = (points_[j] - q).squaredNorm();
                        if (d2 < r2) hits_.emplace_back(j, d2);
                    }
                }
        std::sort(hits_.begin(), hits_.end());
        for (const auto& [j, d2] : hits_) {
            idx.push_back(j);
            dist_sq.push_back(d2);
        }
    }

private:
    [[nodiscard]] std::array<int, 3> cell(const Vec3f& p) const {  // clamped: queries lie in the box
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a)
            c[a] = std::clamp(static_cast<int>(std::floor((p[a] - lo_[a]) / radius_)), 0, dims_[a] - 1);
        return c;
    }
    [[nodiscard]] std::uint32_t linear(const std::array<int, 3>& c) const {
        return static_cast<std::uint32_t>((c[0] * dims_[1] + c[1]) * dims_[2] + c[2]);
    }
    const std::vector<Vec3f>& points_;
    float radius_;
    Vec3f lo_;
    std::array<int, 3> dims_{1, 1, 1};
    std::vector<std::uint32_t> start_, order_;
    static thread_local std::vector<std::pair<std::uint32_t, float>> hits_;
};

thread_local std::vector<std::pair<std::uint32_t, float>> RadiusGrid::hits_;

struct PairFeatures {
    float f1 = 0, f2 = 0, f3 = 0;
    /// (q, p) has the same features as (p, q) — unless neither order swaps: equal |cos|
    /// (parallel normals on a plane, say), where PCL's result depends on the order.
    bool order_independent = true;
};

// PCL swaps the pair when acosf(|a1|) > acosf(|a2|). acos is decreasing with slope ≤ −1, so
// when |a2| exceeds |a1| by more than a few ulps of π the two acosf values differ too and the
// test is |a1| < |a2|; only nearer than that can rounding make them equal (no swap), and only
// there acosf is called.
bool swaps(float angle1, float angle2) {
    const float x = std::fabs(angle1), y = std::fabs(angle2);
    if (x >= y) return false;
    if (y - x > 1e-6f) return true;
    return std::acos(x) > std::acos(y);
}

// pcl::computePairFeatures, operation for operation (4-vectors with w = 0, so the dot products
// round as PCL's SIMD ones do; its float-acos order test, see swaps()): the Darboux frame sits
// on the point whose normal makes the larger angle with the line to the other, so a pair's
// features rarely depend on its order (order_independent).
bool pair_features(const Vec4f& p1, const Vec4f& n1, const Vec4f& p2, const Vec4f& n2, PairFeatures& f) {
    Vec4f d = p2 - p1;
    d[3] = 0.0f;
    const float dist = d.norm();
    if (dist == 0.0f) return false;
    const float angle1 = n1.dot(d) / dist, angle2 = n2.dot(d) / dist;
    f.order_independent = swaps(angle1, angle2) || swaps(angle2, angle1);
    Vec4f u = n1, other = n2;
    if (swaps(angle1, angle2)) {
        u = n2;
        other = n1;
        d *= -1.0f;
        f.f3 = -angle2;
    } else {
        f.f3 = angle1;
    }
    Vec4f v = d.cross3(u);
    v[3] = 0.0f;
    const float v_norm = v.norm();
    if (v_norm == 0.0f) return false;
    v /= v_norm;
    Vec4f w = u.cross3(v);
    w[3] = 0.0f;
    f.f2 = v.dot(other);
    f.f1 = std::atan2(w.dot(other), u.dot(other));
    return true;
}

int bin_of(double normalised) {  // normalised ∈ [0, 1]
    return std::clamp(static_cast<int>(std::floor(kBins * normalised)), 0, kBins - 1);
}

using Spfh = std::array<float, 3 * kBins>;

struct PairBins {
    std::uint16_t bins = 0;  ///< the three bins packed in 16 bits (11³ < 2¹⁶)
    bool order_independent = true;
};

PairBins pair_bins(const Vec4f& p1, const Vec4f& n1, const Vec4f& p2, const Vec4f& n2) {
    PairFeatures f;
    // PCL reports degenerate pairs as all-zero features and its FPFH bins them anyway.
    if (!pair_features(p1, n1, p2, n2, f)) f.f1 = f.f2 = f.f3 = 0.0f;
    const int b1 = bin_of((f.f1 + M_PI) * (1.0f / (2.0f * static_cast<float>(M_PI))));
    const int b2 = bin_of((f.f2 + 1.0) * 0.5);
    const int b3 = bin_of((f.f3 + 1.0) * 0.5);
    return {static_cast<std::uint16_t>((b1 * kBins + b2) * kBins + b3), f.order_independent};
}

struct Neighbourhood {
    std::vector<std::uint32_t> index;  ///< sorted, the point itself included
    std::vector<float> dist_sq;
    std::vector<std::uint16_t> bins;   ///< the pair with index[k]; unused for the point itself
};

Fpfh weighted_sum(const Neighbourhood& nb, const std::vector<Spfh>& spfh, const std::vector<std::int32_t>& row) {
    Fpfh out{};
    std::array<double, 3> sum{0.0, 0.0, 0.0};
    for (std::size_t k = 0; k < nb.index.size(); ++k) {
        if (nb.dist_sq[k] == 0.0f) continue;  // the keypoint itself (and exact duplicates)
        const float weight = 1.0f / nb.dist_sq[k];
        const Spfh& h = spfh[row[nb.index[k]]];
        for (int b = 0; b < 3 * kBins; ++b) {
            const float v = h[b] * weight;
            sum[b / kBins] += v;
            out[b] += v;
        }
    }
    for (int b = 0; b < 3 * kBins; ++b)
        if (sum[b / kBins] != 0.0) out[b] = static_cast<float>(out[b] * (100.0 / sum[b / kBins]));
    return out;
}

}  // namespace

std::vector<Fpfh> fpfh_descriptors(const PointCloud& cloud, const std::vector<int>& keypoints, double radius_mm) {
    const std::size_t n = cloud.size();
    std::vector<Vec3f> pts(n);
    std::vector<Vec4f> pts4(n), nrm4(n);
    std::vector<char> finite(n, 1);
    for (std::size_t i = 0; i < n; ++i) {
        pts[i] = cloud.points[i].cast<float>();
        const Vec3f nf = cloud.has_normals() ? Vec3f(cloud.normals[i].cast<float>()) : Vec3f::Zero();
        pts4[i] = Vec4f(pts[i].x(), pts[i].y(), pts[i].z(), 0.0f);
        nrm4[i] = Vec4f(nf.x(), nf.y(), nf.z(), 0.0f);
        finite[i] = pts[i].allFinite() && nf.allFinite();
    }
    const RadiusGrid grid(pts, finite, static_cast<float>(radius_mm));  // non-finite: nobody's neighbour
    std::vector<Neighbourhood> nbhd(n);
    auto find = [&](std::uint32_t i) { grid.query(pts[i], nbhd[i].index, nbhd[i].dist_sq); };

    // The keypoints' supports, then every point in them: those need an SPFH.
    const auto kp_count = static_cast<std::ptrdiff_t>(keypoints.size());
#pragma omp parallel for schedule(dynamic, 32)
    for (std::ptrdiff_t k = 0; k < kp_count; ++k)
        if (finite[keypoints[k]]) find(static_cast<std::uint32_t>(keypoints[k]));
    std::vector<std::int32_t> row(n, -1);
    std::vector<std::uint32_t> spfh_points;
    for (std::ptrdiff_t k = 0; k < kp_count; ++k)
        for (std::uint32_t j : nbhd[keypoints[k]].index)
            if (row[j] < 0) {
                row[j] = static_cast<std::int32_t>(spfh_points.size());
                spfh_points.push_back(j);
            }
    const auto spfh_count = static_cast<std::ptrdiff_t>(spfh_points.size());
#pragma omp parallel for schedule(dynamic, 32)
    for (std::ptrdiff_t s = 0; s < spfh_count; ++s)
        if (nbhd[spfh_points[s]].index.empty()) find(spfh_points[s]);

    // Each pair's features once: they rarely depend on its order (PairFeatures), so the
    // pair (p, q) with p < q is computed by p and also written into q's slot for p. A
    // neighbour without an SPFH of its own never computes, so p does it whichever is smaller.
    for (std::uint32_t p : spfh_points) nbhd[p].bins.assign(nbhd[p].index.size(), 0);
#pragma omp parallel for schedule(dynamic, 32)
    for (std::ptrdiff_t s = 0; s < spfh_count; ++s) {
        const std::uint32_t p = spfh_points[s];
        Neighbourhood& np = nbhd[p];
        for (std::size_t k = 0; k < np.index.size(); ++k) {
            const std::uint32_t q = np.index[k];
            if (q == p || (q < p && row[q] >= 0)) continue;
            const PairBins pq = pair_bins(pts4[p], nrm4[p], pts4[q], nrm4[q]);
            np.bins[k] = pq.bins;
            if (row[q] < 0) continue;
            Neighbourhood& nq = nbhd[q];  // q > p: only p's thread writes q's slot for p
            const auto it = std::lower_bound(nq.index.begin(), nq.index.end(), p);
            nq.bins[it - nq.index.begin()] =
                pq.order_independent ? pq.bins : pair_bins(pts4[q], nrm4[q], pts4[p], nrm4[p]).bins;
        }
    }
    std::vector<Spfh> spfh(spfh_points.size());
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t s = 0; s < spfh_count; ++s) {
        const std::uint32_t p = spfh_points[s];
        const Neighbourhood& np = nbhd[p];
        const float incr = 100.0f / static_cast<float>(np.index.size() - 1);
        Spfh& h = spfh[s];
        h.fill(0.0f);
        for (std::size_t k = 0; k < np.index.size(); ++k) {
            if (np.index[k] == p) continue;
            const int b = np.bins[k];
            h[b / (kBins * kBins)] += incr;
            h[kBins + (b / kBins) % kBins] += incr;
            h[2 * kBins + b % kBins] += incr;
        }
    }
    std::vector<Fpfh> out(keypoints.size());
#pragma omp parallel for schedule(dynamic, 32)
    for (std::ptrdiff_t k = 0; k < kp_count; ++k) {
        const Neighbourhood& nb = nbhd[keypoints[k]];
        if (nb.index.empty()) {  // not finite: PCL marks it NaN, and so do callers' checks
            out[k].fill(std::numeric_limits<float>::quiet_NaN());
            continue;
        }
        out[k] = weighted_sum(nb, spfh, row);
    }
    return out;
}

}  // namespace easyreg
