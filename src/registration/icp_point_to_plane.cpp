#include <Eigen/Cholesky>

#include "icp_core.hpp"

namespace easyreg::detail {

Pose point_to_plane_step(const std::vector<IcpPair>& pairs, const std::vector<double>& w, const Pose& T) {
    // Rotating about the pairs' centroid rather than the frame origin keeps the 6×6 system
    // well scaled when the anatomy is half a metre from the camera.
    double wsum = 0.0;
    Vec3 c = Vec3::Zero();
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        wsum += w[k];
        c += w[k] * pairs[k].p;
    }
    if (wsum <= 0.0) return T;
    c /= wsum;
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        const auto& pr = pairs[k];
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = (pr.p - c).cross(pr.n);
        J.tail<3>() = pr.n;
        H.noalias() += w[k] * J * J.transpose();
        g.noalias() += w[k] * pr.r * J;
    }
    // A whisper of damping: a flat patch leaves three directions free, and the step must stay
    // finite there (the quality report flags it); elsewhere it changes nothing measurable.
    H.diagonal().array() += 1e-9 * H.trace() / 6.0 + 1e-12;
    const Eigen::Matrix<double, 6, 1> xi = H.ldlt().solve(-g);
    if (!xi.allFinite()) return T;
    Pose step = Pose::Identity();
    const double angle = xi.head<3>().norm();
    if (angle > 0.0) step.linear() = Eigen::AngleAxisd(angle, xi.head<3>() / angle).toRotationMatrix();
    step.translation() = c - step.linear() * c + xi.tail<3>();
    return step * T;
}

}  // namespace easyreg::detail
