#include <Eigen/Eigenvalues>
#include <cmath>

#include "icp_core.hpp"

namespace easyreg::detail {

void fill_quality(const PairSet& set, const IcpParams& params, IcpResult& out) {
    // The last pairs were found at the final pose or within one converged step of it: re-place
    // their source points at the final pose rather than search again.
    const Pose& T = out.T_target_source;
    struct Inlier {
        Vec3 p, n;
        double r;  // along the target normal, whatever the metric
    };
    std::vector<Inlier> inl;
    inl.reserve(set.pairs.size());
    for (const auto& pr : set.pairs) {
        const Vec3 p = T * pr.src;
        if ((p - pr.q).norm() <= params.inlier_distance_mm) inl.push_back({p, pr.n, pr.n.dot(p - pr.q)});
    }
    const int used = set.used();
    out.inliers = static_cast<int>(inl.size());
    out.inlier_fraction = used > 0 ? static_cast<double>(inl.size()) / used : 0.0;
    if (inl.empty()) {
        out.rmse_mm = 0.0;
        out.conditioning = 0.0;
        out.ill_conditioned = true;
        return;
    }
    double ss = 0.0;
    Vec3 c = Vec3::Zero();
    for (const auto& pr : inl) {
        ss += pr.r * pr.r;
        c += pr.p;
    }
    out.rmse_mm = std::sqrt(ss / inl.size());
    c /= static_cast<double>(inl.size());
    // The information a point-to-plane fit has about each pose direction; rotations are scaled
    // by the inliers' RMS radius so they compare with translations in mm.
    double r2 = 0.0;
    for (const auto& pr : inl) r2 += (pr.p - c).squaredNorm();
    const double L = std::sqrt(r2 / inl.size());
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    for (const auto& pr : inl) {
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = (pr.p - c).cross(pr.n) / std::max(L, 1e-9);
        J.tail<3>() = pr.n;
        H.noalias() += J * J.transpose();
    }
    const auto ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(H).eigenvalues();
    out.conditioning = ev(5) > 0 ? std::max(0.0, ev(0)) / ev(5) : 0.0;
    out.ill_conditioned = out.conditioning < params.ill_conditioned_ratio;
}

}  // namespace easyreg::detail
