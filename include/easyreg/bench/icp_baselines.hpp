#pragma once
// Library ICP rows for `easyreg bench icp`, run on the same pairs as our methods: PCL's
// IterativeClosestPoint, IterativeClosestPointWithNormals and GeneralizedIterativeClosestPoint,
// and, when Open3D's C++ library was found at build time, its point-to-point, point-to-plane
// and generalized ICP. Benchmark-only: never in the product path.
#include <string>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg::bench {

struct IcpBaselineParams {
    int max_iterations = 50;
    double max_pair_distance_mm = 20.0;
};

struct IcpBaselineResult {
    Pose T_target_source = Pose::Identity();
    double time_ms = 0.0;   ///< the whole library call (it builds its own search trees)
    bool converged = false; ///< as the library reports it
};

/// "pcl_icp", "pcl_icp_normals", "pcl_gicp"; with Open3D also "open3d_point_to_point",
/// "open3d_point_to_plane", "open3d_gicp".
[[nodiscard]] std::vector<std::string> available_icp_baselines();

/// `target` needs normals for the point-to-plane rows; `source` normals are passed where a
/// library uses them.
[[nodiscard]] IcpBaselineResult run_icp_baseline(const std::string& name, const PointCloud& target,
                                                 const PointCloud& source, const Pose& T_target_source_init,
                                                 const IcpBaselineParams& params = {});

}  // namespace easyreg::bench
