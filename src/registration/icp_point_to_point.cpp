#include <Eigen/SVD>

#include "icp_core.hpp"

namespace easyreg::detail {

Pose point_to_point_step(const std::vector<IcpPair>& pairs, const std::vector<double>& w) {
    // Closed form for fixed pairs and weights: centroids, then the rotation by SVD.
    double wsum = 0.0;
    Vec3 cs = Vec3::Zero(), cq = Vec3::Zero();
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        wsum += w[k];
        cs += w[k] * pairs[k].src;
        cq += w[k] * pairs[k].q;
    }
    Pose T = Pose::Identity();
    if (wsum <= 0.0) return T;
    cs /= wsum;
    cq /= wsum;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < pairs.size(); ++k) H += w[k] * (pairs[k].src - cs) * (pairs[k].q - cq).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
    T.translation() = cq - T.linear() * cs;
    return T;
}

}  // namespace easyreg::detail
