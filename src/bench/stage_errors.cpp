#include "easyreg/bench/stage_errors.hpp"

#include <cmath>
#include <random>

#include "easyreg/core/stats.hpp"

namespace easyreg::bench {
namespace {

double angle_deg(const Eigen::Matrix3d& R) {
    return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI;
}

Eigen::Matrix3d about_z_deg(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix(); }

}  // namespace

StageErrorStats stage_relative_errors(const std::vector<std::vector<Pose>>& poses, const std::vector<Vec3>& offset,
                                      const std::vector<double>& rotation_deg, bool rotation, const Vec3& centre,
                                      int samples, std::uint64_t seed) {
    StageErrorStats out;
    std::vector<std::size_t> pairs;  // k: positions k and k + 1
    for (std::size_t k = 0; k < poses.size(); ++k) {
        if (poses[k].empty()) ++out.positions_without_pose;
        if (k + 1 < poses.size() && !poses[k].empty() && !poses[k + 1].empty()) pairs.push_back(k);
    }
    if (pairs.empty() || samples <= 0) return out;
    std::mt19937_64 rng(seed);
    std::vector<double> scalar, vector;
    for (int s = 0; s < samples; ++s) {
        const std::size_t k = pairs[std::uniform_int_distribution<std::size_t>(0, pairs.size() - 1)(rng)];
        const Pose& A = poses[k][std::uniform_int_distribution<std::size_t>(0, poses[k].size() - 1)(rng)];
        const Pose& B = poses[k + 1][std::uniform_int_distribution<std::size_t>(0, poses[k + 1].size() - 1)(rng)];
        if (rotation) {
            const Eigen::Matrix3d measured = B.linear() * A.linear().transpose();
            const Eigen::Matrix3d known = about_z_deg(rotation_deg[k + 1]) * about_z_deg(rotation_deg[k]).transpose();
            scalar.push_back(std::abs(angle_deg(measured) - angle_deg(known)));
            vector.push_back(angle_deg(known.transpose() * measured));
        } else {
            const Vec3 measured = B * centre - A * centre;
            const Vec3 known = offset[k + 1] - offset[k];
            scalar.push_back(std::abs(measured.norm() - known.norm()));
            vector.push_back((measured - known).norm());
        }
    }
    out.samples = scalar.size();
    out.median = quantile(scalar, 0.5);
    out.q25 = quantile(scalar, 0.25);
    out.q75 = quantile(scalar, 0.75);
    out.vector_median = quantile(vector, 0.5);
    out.vector_q25 = quantile(vector, 0.25);
    out.vector_q75 = quantile(vector, 0.75);
    return out;
}

}  // namespace easyreg::bench
