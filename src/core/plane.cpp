#include "easyreg/core/plane.hpp"

#include <Eigen/Eigenvalues>
#include <random>

namespace easyreg {

Plane fit_plane(const std::vector<Vec3>& pts, const std::vector<int>& idx) {
    const std::size_t n = idx.empty() ? pts.size() : idx.size();
    auto at = [&](std::size_t k) -> const Vec3& { return idx.empty() ? pts[k] : pts[idx[k]]; };
    Vec3 c = Vec3::Zero();
    for (std::size_t k = 0; k < n; ++k) c += at(k);
    c /= static_cast<double>(std::max<std::size_t>(n, 1));
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < n; ++k) cov += (at(k) - c) * (at(k) - c).transpose();
    Plane p;
    p.normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    p.offset = -p.normal.dot(c);
    return p;
}

std::optional<DominantPlane> dominant_plane(const std::vector<Vec3>& pts, double threshold_mm,
                                            int iterations, std::uint64_t seed) {
    if (pts.size() < 3) return std::nullopt;
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    std::size_t best_count = 0;
    Plane best;
    for (int it = 0; it < iterations; ++it) {
        const Vec3 &a = pts[pick(rng)], &b = pts[pick(rng)], &c = pts[pick(rng)];
        Vec3 n = (b - a).cross(c - a);
        if (n.norm() < 1e-9) continue;
        n.normalize();
        const Plane cand{n, -n.dot(a)};
        std::size_t count = 0;
        for (const auto& p : pts) count += std::abs(cand.distance(p)) <= threshold_mm;
        if (count > best_count) {
            best_count = count;
            best = cand;
        }
    }
    if (best_count < 3) return std::nullopt;
    DominantPlane out;
    for (int refine = 0; refine < 2; ++refine) {
        out.inliers.clear();
        for (std::size_t i = 0; i < pts.size(); ++i)
            if (std::abs(best.distance(pts[i])) <= threshold_mm) out.inliers.push_back(static_cast<int>(i));
        best = fit_plane(pts, out.inliers);
    }
    out.plane = best;
    return out;
}

}  // namespace easyreg
