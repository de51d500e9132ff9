// ICP baselines: PCL and Open3D types stay in this file.
#include "easyreg/bench/icp_baselines.hpp"

#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <chrono>
#include <stdexcept>

#include "pcl_convert.hpp"

#ifdef EASYREG_HAVE_OPEN3D
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/GeneralizedICP.h>
#include <open3d/pipelines/registration/Registration.h>
#endif

namespace easyreg::bench {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

template <class Reg>
void configure(Reg& reg, const IcpBaselineParams& p) {
    reg.setMaximumIterations(p.max_iterations);
    reg.setMaxCorrespondenceDistance(p.max_pair_distance_mm);
    // Stop on a step below ~1e-4 mm / rad² (PCL compares squared increments), as ours do.
    reg.setTransformationEpsilon(1e-8);
    reg.setEuclideanFitnessEpsilon(1e-10);
}

template <class Reg, class CloudPtr>
IcpBaselineResult run_pcl(Reg& reg, const CloudPtr& target, const CloudPtr& source, const Pose& init,
                          const IcpBaselineParams& p) {
    configure(reg, p);
    const auto t0 = Clock::now();
    reg.setInputTarget(target);
    reg.setInputSource(source);
    typename CloudPtr::element_type aligned;
    reg.align(aligned, init.matrix().cast<float>());
    IcpBaselineResult r;
    r.time_ms = ms_since(t0);
    r.converged = reg.hasConverged();
    r.T_target_source.matrix() = reg.getFinalTransformation().template cast<double>();
    return r;
}

#ifdef EASYREG_HAVE_OPEN3D
namespace o3r = open3d::pipelines::registration;

IcpBaselineResult run_open3d(const std::string& name, const PointCloud& target, const PointCloud& source,
                             const Pose& init, const IcpBaselineParams& p) {
    open3d::geometry::PointCloud dst, src;
    dst.points_ = target.points;
    if (target.has_normals()) dst.normals_ = target.normals;
    src.points_ = source.points;
    if (source.has_normals()) src.normals_ = source.normals;
    const o3r::ICPConvergenceCriteria criteria(1e-6, 1e-6, p.max_iterations);
    const auto t0 = Clock::now();
    o3r::RegistrationResult res;
    if (name == "open3d_point_to_point")
        res = o3r::RegistrationICP(src, dst, p.max_pair_distance_mm, init.matrix(),
                                   o3r::TransformationEstimationPointToPoint(false), criteria);
    else if (name == "open3d_point_to_plane")
        res = o3r::RegistrationICP(src, dst, p.max_pair_distance_mm, init.matrix(),
                                   o3r::TransformationEstimationPointToPlane(), criteria);
    else
        res = o3r::RegistrationGeneralizedICP(src, dst, p.max_pair_distance_mm, init.matrix(),
                                              o3r::TransformationEstimationForGeneralizedICP(), criteria);
    IcpBaselineResult r;
    r.time_ms = ms_since(t0);
    r.converged = res.fitness_ > 0.0;
    r.T_target_source.matrix() = res.transformation_;
    return r;
}
#endif

}  // namespace

std::vector<std::string> available_icp_baselines() {
    std::vector<std::string> names{"pcl_icp", "pcl_icp_normals", "pcl_gicp"};
#ifdef EASYREG_HAVE_OPEN3D
    names.insert(names.end(), {"open3d_point_to_point", "open3d_point_to_plane", "open3d_gicp"});
#endif
    return names;
}

IcpBaselineResult run_icp_baseline(const std::string& name, const PointCloud& target, const PointCloud& source,
                                   const Pose& init, const IcpBaselineParams& p) {
    if (name == "pcl_icp") {
        pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> reg;
        return run_pcl(reg, detail::to_pcl_xyz(target.points), detail::to_pcl_xyz(source.points), init, p);
    }
    if (name == "pcl_icp_normals") {
        if (!target.has_normals()) throw std::invalid_argument("pcl_icp_normals needs target normals");
        pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> reg;
        return run_pcl(reg, detail::to_pcl_normals(target), detail::to_pcl_normals(source), init, p);
    }
    if (name == "pcl_gicp") {
        pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> reg;
        return run_pcl(reg, detail::to_pcl_xyz(target.points), detail::to_pcl_xyz(source.points), init, p);
    }
#ifdef EASYREG_HAVE_OPEN3D
    if (name.rfind("open3d_", 0) == 0) return run_open3d(name, target, source, init, p);
#endif
    throw std::invalid_argument("unknown ICP baseline '" + name + "'");
}

}  // namespace easyreg::bench
