#pragma once
// The least-squares rigid transform between paired points (Kabsch / Arun: centroids, SVD of
// the cross-covariance, the determinant fix against reflections), and how well spread a point
// set is for determining one.
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

/// argmin over rotations R of Σ |b_k − R a_k|² given H = Σ a_k b_kᵀ (SVD, det fix).
[[nodiscard]] Eigen::Matrix3d rotation_from_cross_covariance(const Eigen::Matrix3d& H);

/// argmin over rigid T of Σ w_i |T·from_i − to_i|² (w empty: all 1). Identity when the weights
/// sum to zero. The caller checks degeneracy (spread_ratios).
[[nodiscard]] Pose rigid_fit(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                             const std::vector<double>& weights = {});

/// Square roots of the eigenvalue ratios of the points' covariance, λ₀ ≤ λ₁ ≤ λ₂:
/// line = √(λ₁/λ₂) (0: collinear), plane = √(λ₀/λ₂) (0: coplanar).
struct SpreadRatios {
    double line = 0.0, plane = 0.0;
};
/// Over `points[indices]`, or all points when `indices` is empty.
[[nodiscard]] SpreadRatios spread_ratios(const std::vector<Vec3>& points, const std::vector<int>& indices = {});

}  // namespace easyreg
