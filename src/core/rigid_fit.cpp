#include "easyreg/rigid_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

namespace easyreg {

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
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
    T.translation() = ct - T.linear() * cf;
    return T;
}

double collinearity_ratio(const std::vector<Vec3>& pts) {
    if (pts.size() < 2) return 0.0;
    Vec3 c = Vec3::Zero();
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
    const Vec3 ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();  // ascending
    return ev(2) > 0 ? std::sqrt(std::max(0.0, ev(1)) / ev(2)) : 0.0;
}

}  // namespace easyreg
