#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "icp_core.hpp"

namespace easyreg::detail {

namespace {

struct Inlier {
    Vec3 p, n;
    double r;  // along the target normal, whatever the metric
};

/// Of every small rigid motion about `c`, the smallest ratio of the point-to-plane residual it
/// causes to the displacement it causes, both as mean squares over the points: the smallest
/// eigenvalue of H v = λ M v, H the point-to-plane information, M the points' displacement
/// energy (translations: N·I; rotations: the inertia about c). In [0, 1]; 0 where the surface
/// lets the pose slide (a plane, a cylinder's roll and axis, a sphere's rotations). Each
/// rotation axis is weighed by how far the points lie from it, so a long bone's roll is judged
/// by its own radius, not by the bone's length.
double weakest_motion_visibility(const std::vector<Inlier>& inliers, const Vec3& c) {
    using Mat6 = Eigen::Matrix<double, 6, 6>;
    Mat6 H = Mat6::Zero(), M = Mat6::Zero();
    const double n = static_cast<double>(inliers.size());
    for (const auto& in : inliers) {
        const Vec3 q = in.p - c;
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = q.cross(in.n);
        J.tail<3>() = in.n;
        H.noalias() += J * J.transpose();
        M.topLeftCorner<3, 3>() += q.squaredNorm() * Eigen::Matrix3d::Identity() - q * q.transpose();
    }
    // Inliers on one line leave the rotation about it moving nothing: 1 mm² keeps M invertible
    // and such a rotation then counts as a free slide.
    M.topLeftCorner<3, 3>() += n * Eigen::Matrix3d::Identity();
    M.bottomRightCorner<3, 3>() = n * Eigen::Matrix3d::Identity();
    const Eigen::GeneralizedSelfAdjointEigenSolver<Mat6> solver(H, M, Eigen::EigenvaluesOnly);
    if (solver.info() != Eigen::Success) return 0.0;
    return std::clamp(solver.eigenvalues()(0), 0.0, 1.0);
}

}  // namespace

void fill_quality(const PairSet& set, const IcpParams& params, IcpResult& out) {
    // The last pairs were found at the final pose or within one converged step of it: re-place
    // their source points at the final pose rather than search again.
    const Pose& T = out.T_target_source;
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
        out.slide_sd_mm = std::numeric_limits<double>::infinity();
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
    out.conditioning = weakest_motion_visibility(inl, c);
    // The weakest motion's standard deviation from the residual noise, as if each inlier
    // were an independent measurement (up to a cap: beyond it neighbouring pixels share their
    // errors). Exact degeneracy (0) is infinitely uncertain, whatever the point count.
    const double sigma = std::max(out.rmse_mm, params.slide_noise_floor_mm);
    const double n_independent = std::min<double>(static_cast<double>(inl.size()), params.slide_independent_points);
    out.slide_sd_mm = out.conditioning > 0 ? sigma / std::sqrt(out.conditioning * n_independent)
                                           : std::numeric_limits<double>::infinity();
    out.ill_conditioned = !(out.slide_sd_mm <= params.max_slide_sd_mm);
}

}  // namespace easyreg::detail
