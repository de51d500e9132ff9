#include "easyreg/core/rigid_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace easyreg {

Eigen::Matrix3d rotation_from_cross_covariance(const Eigen::Matrix3d& H) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixV() * D * svd.matrixU().transpose();
}

Pose rigid_fit(const std::vector<Vec3>& from, const std::vector<Vec3>& to, const std::vector<double>& w) {
    const std::size_t n = std::min(from.size(), to.size());
    auto weight = [&](std::size_t i) { return w.empty() ? 1.0 : w[i]; };
    double wsum = 0.0;
    Vec3 cf = Vec3::Zero(), ct = Vec3::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        wsum += weight(i);
        cf += weight(i) * from[i];
        ct += weight(i) * to[i];
    }
    Pose T = Pose::Identity();
    if (wsum <= 0.0) return T;
    cf /= wsum;
    ct /= wsum;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i) H += weight(i) * (from[i] - cf) * (to[i] - ct).transpose();
    T.linear() = rotation_from_cross_covariance(H);
    T.translation() = ct - T.linear() * cf;
    return T;
}

SpreadRatios spread_ratios(const std::vector<Vec3>& pts, const std::vector<int>& idx) {
    const std::size_t n = idx.empty() ? pts.size() : idx.size();
    auto at = [&](std::size_t k) -> const Vec3& { return idx.empty() ? pts[k] : pts[idx[k]]; };
    SpreadRatios r;
    if (n < 2) return r;
    Vec3 c = Vec3::Zero();
    for (std::size_t k = 0; k < n; ++k) c += at(k);
    c /= static_cast<double>(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < n; ++k) cov += (at(k) - c) * (at(k) - c).transpose();
    const Vec3 ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();  // ascending
    const double l2 = std::max(ev(2), 1e-300);
    r.line = std::sqrt(std::max(ev(1), 0.0) / l2);
    r.plane = std::sqrt(std::max(ev(0), 0.0) / l2);
    return r;
}

}  // namespace easyreg
