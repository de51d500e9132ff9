#pragma once
// Local surface features for global registration (paper: "Coarse Registration via Modified
// TEASER++ with Curvature-Aware Sampling"): normals and curvature, curvature-aware keypoints,
// FPFH descriptors. Lengths in mm. PCL does the normals inside the .cpp; FPFH is our own, in
// PCL's variant (fpfh.cpp).
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

enum class KeypointSampling {
    curvature,  ///< P(p_i) ∝ k_i (the paper's sampling), with a minimum spacing
    uniform,    ///< every point equally likely, same spacing (the ablation)
};

struct FeatureParams {
    double voxel_mm = 3.0;            ///< clouds are voxel-thinned to this before features
    double normal_radius_mm = 7.5;    ///< PCA neighbourhood for normals and curvature
    double fpfh_radius_mm = 18.0;     ///< FPFH support radius
    double keypoint_spacing_mm = 5.0; ///< no two keypoints closer than this
    int max_keypoints = 400;          ///< keypoints per cloud
    KeypointSampling sampling = KeypointSampling::curvature;
    std::uint64_t seed = 1;
};

using Fpfh = std::array<float, 33>;

/// A cloud prepared for matching: the thinned cloud (with normals and curvature) and its
/// keypoints with descriptors.
struct FeatureCloud {
    PointCloud cloud;                 ///< voxel-thinned, normals
    std::vector<double> curvature;    ///< surface variation λ0/(λ0+λ1+λ2) per point of `cloud`
    std::vector<int> keypoints;       ///< indices into `cloud`
    std::vector<Fpfh> descriptors;    ///< one per keypoint
};

/// Voxel grid thinning (centroid of each occupied voxel; normals averaged and renormalised).
[[nodiscard]] PointCloud voxel_downsample(const PointCloud& cloud, double voxel_mm);

/// PCA normals and curvature within `radius_mm`. Normals are oriented towards `viewpoint`
/// when given (scene: the camera at the origin); otherwise the cloud's existing normals decide
/// each new normal's sign (model: outward mesh normals).
void estimate_normals_and_curvature(PointCloud& cloud, std::vector<double>& curvature,
                                    double radius_mm, const std::optional<Vec3>& viewpoint);

/// Keypoints with the given sampling, at least `spacing_mm` apart, at most `max_keypoints`.
[[nodiscard]] std::vector<int> sample_keypoints(const PointCloud& cloud,
                                                const std::vector<double>& curvature,
                                                const FeatureParams& params);

/// FPFH of the given points of a cloud with normals, over the whole cloud as support: PCL's
/// FPFHEstimation to float rounding (tested against it), on every core. A keypoint that is not
/// finite gets NaN.
[[nodiscard]] std::vector<Fpfh> fpfh_descriptors(const PointCloud& cloud_with_normals,
                                                 const std::vector<int>& keypoints, double radius_mm);

/// Points of `cloud` a camera looking along `view_dir` would see: facing it, and not hidden
/// behind nearer points (an orthographic z-buffer with `cell_mm` cells, `depth_tolerance_mm`).
[[nodiscard]] std::vector<int> visible_from(const PointCloud& cloud, const Vec3& view_dir,
                                            double cell_mm, double depth_tolerance_mm);

/// `count` directions spread evenly over the sphere (Fibonacci lattice).
[[nodiscard]] std::vector<Vec3> sphere_directions(int count);

}  // namespace easyreg
