#pragma once
// Plane fitting: least squares and RANSAC for the dominant plane (the operating table, a
// retro-reflective patch).
#include <cstdint>
#include <optional>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

struct Plane {
    Vec3 normal = Vec3::UnitZ();  ///< unit
    double offset = 0.0;          ///< normal·p + offset = 0 on the plane
    [[nodiscard]] double distance(const Vec3& p) const { return normal.dot(p) + offset; }
};

/// Least-squares plane through the given points (all of them when `indices` is empty).
[[nodiscard]] Plane fit_plane(const std::vector<Vec3>& points, const std::vector<int>& indices = {});

struct DominantPlane {
    Plane plane;
    std::vector<int> inliers;  ///< points within the threshold of the plane
};

/// RANSAC for the plane with the most points within `threshold_mm`, refined by least squares
/// on its inliers. Deterministic for a seed. nullopt for fewer than 3 points.
[[nodiscard]] std::optional<DominantPlane> dominant_plane(const std::vector<Vec3>& points,
                                                          double threshold_mm, int iterations = 200,
                                                          std::uint64_t seed = 1);

}  // namespace easyreg
