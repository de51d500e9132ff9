#pragma once
// Library baselines for `easyreg bench global`, run on the same scenes and the same FPFH
// features as our pipeline: PCL's SampleConsensusPrerejective and, when Open3D's C++ library
// was found at build time, Open3D's feature-matching RANSAC and FGR. Benchmark-only: never in
// the product path.
#include <string>
#include <vector>

#include "easyreg/registration/features.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg::bench {

struct BaselineResult {
    Pose T_camera_model = Pose::Identity();
    double solve_ms = 0.0;   ///< the baseline's own time (features are shared and timed apart)
    bool returned = false;   ///< the library reported a transform
};

/// Names of the baselines this build has: "pcl_prerejective", and "open3d_ransac" and
/// "open3d_fgr" when built with Open3D.
[[nodiscard]] std::vector<std::string> available_baselines();

/// `model` and `scene`: features as GlobalRegistration computes them (keypoints with
/// descriptors; the model's keypoints may repeat a point described from several views).
/// `distance_mm`: the inlier distance the libraries use (we pass 1.5 voxels).
[[nodiscard]] BaselineResult run_baseline(const std::string& name, const FeatureCloud& model,
                                          const FeatureCloud& scene, double distance_mm);

/// PCL's FPFHEstimationOMP on the same inputs as easyreg::fpfh_descriptors: the reference our
/// own implementation is tested against (and what the pipeline used before it).
[[nodiscard]] std::vector<Fpfh> pcl_fpfh_descriptors(const PointCloud& cloud_with_normals,
                                                     const std::vector<int>& keypoints, double radius_mm);

}  // namespace easyreg::bench
