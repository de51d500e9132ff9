#pragma once
// The least-squares rigid transform between paired points (Kabsch / Arun: centroids, SVD of
// the cross-covariance, the determinant fix against reflections).
#include <vector>

#include "easyreg/types.hpp"

namespace easyreg {

/// argmin over rigid T of Σ w_i |T·from_i − to_i|² (w empty: all 1). Identity when the weights
/// sum to zero. The caller checks degeneracy (fewer than 3 non-collinear points).
[[nodiscard]] Pose rigid_fit(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                             const std::vector<double>& weights = {});

/// √(λ₂/λ₁) of the points' spread: 0 for collinear points, 1 for an isotropic cloud.
[[nodiscard]] double collinearity_ratio(const std::vector<Vec3>& points);

}  // namespace easyreg
