// Baselines: PCL and Open3D types stay in this file.
#include "easyreg/bench/baselines.hpp"

#include <pcl/features/fpfh_omp.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <chrono>

#include "pcl_convert.hpp"
#include <stdexcept>

#ifdef EASYREG_HAVE_OPEN3D
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/FastGlobalRegistration.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>
#endif

namespace easyreg::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<Vec3> keypoint_positions(const FeatureCloud& f) {
    std::vector<Vec3> out;
    out.reserve(f.keypoints.size());
    for (int i : f.keypoints) out.push_back(f.cloud.points[i]);
    return out;
}

BaselineResult pcl_prerejective(const FeatureCloud& model, const FeatureCloud& scene, double dist) {
    using P = pcl::PointNormal;
    auto to_cloud = [](const FeatureCloud& f) {
        PointCloud kp;
        kp.points = keypoint_positions(f);
        return detail::to_pcl_normals(kp);
    };
    auto to_features = [](const FeatureCloud& f) { return detail::to_pcl_fpfh(f.descriptors); };
    pcl::SampleConsensusPrerejective<P, P, pcl::FPFHSignature33> align;
    align.setInputSource(to_cloud(model));
    align.setSourceFeatures(to_features(model));
    align.setInputTarget(to_cloud(scene));
    align.setTargetFeatures(to_features(scene));
    align.setMaximumIterations(20000);
    align.setNumberOfSamples(3);
    align.setCorrespondenceRandomness(5);
    align.setSimilarityThreshold(0.9f);
    align.setMaxCorrespondenceDistance(static_cast<float>(dist));
    align.setInlierFraction(0.25f);
    pcl::PointCloud<P> aligned;
    const auto t0 = Clock::now();
    align.align(aligned);
    BaselineResult r;
    r.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    r.returned = align.hasConverged();
    r.T_camera_model.matrix() = align.getFinalTransformation().cast<double>();
    return r;
}

#ifdef EASYREG_HAVE_OPEN3D
namespace o3r = open3d::pipelines::registration;

void to_open3d(const FeatureCloud& f, open3d::geometry::PointCloud& cloud, o3r::Feature& feature) {
    cloud.points_ = keypoint_positions(f);
    feature.Resize(33, static_cast<int>(f.descriptors.size()));
    for (std::size_t i = 0; i < f.descriptors.size(); ++i)
        for (int b = 0; b < 33; ++b) feature.data_(b, static_cast<int>(i)) = f.descriptors[i][b];
}

BaselineResult open3d_baseline(const std::string& name, const FeatureCloud& model, const FeatureCloud& scene,
                               double dist) {
    open3d::geometry::PointCloud src, dst;
    o3r::Feature fs, fd;
    to_open3d(model, src, fs);
    to_open3d(scene, dst, fd);
    const auto t0 = Clock::now();
    o3r::RegistrationResult res;
    if (name == "open3d_ransac") {
        const o3r::CorrespondenceCheckerBasedOnEdgeLength edge(0.9);
        const o3r::CorrespondenceCheckerBasedOnDistance distance(dist);
        res = o3r::RegistrationRANSACBasedOnFeatureMatching(
            src, dst, fs, fd, false, dist, o3r::TransformationEstimationPointToPoint(false), 3,
            {std::cref<o3r::CorrespondenceChecker>(edge), std::cref<o3r::CorrespondenceChecker>(distance)},
            o3r::RANSACConvergenceCriteria(100000, 0.999));
    } else {
        o3r::FastGlobalRegistrationOption opt;
        opt.use_absolute_scale_ = true;  // millimetres, not a normalised cloud
        opt.maximum_correspondence_distance_ = dist;
        res = o3r::FastGlobalRegistrationBasedOnFeatureMatching(src, dst, fs, fd, opt);
    }
    BaselineResult r;
    r.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    r.returned = res.fitness_ > 0.0;
    r.T_camera_model.matrix() = res.transformation_;
    return r;
}
#endif

}  // namespace

std::vector<std::string> available_baselines() {
    std::vector<std::string> names{"pcl_prerejective"};
#ifdef EASYREG_HAVE_OPEN3D
    names.push_back("open3d_ransac");
    names.push_back("open3d_fgr");
#endif
    return names;
}

BaselineResult run_baseline(const std::string& name, const FeatureCloud& model, const FeatureCloud& scene,
                            double distance_mm) {
    if (name == "pcl_prerejective") return pcl_prerejective(model, scene, distance_mm);
#ifdef EASYREG_HAVE_OPEN3D
    if (name == "open3d_ransac" || name == "open3d_fgr") return open3d_baseline(name, model, scene, distance_mm);
#endif
    throw std::invalid_argument("unknown baseline '" + name + "'");
}

std::vector<Fpfh> pcl_fpfh_descriptors(const PointCloud& cloud, const std::vector<int>& keypoints, double radius_mm) {
    const auto pc = detail::to_pcl_normals(cloud);
    auto kp = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
    for (int i : keypoints) kp->push_back((*pc)[i]);
    pcl::FPFHEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> fpfh;
    fpfh.setNumberOfThreads(0);
    fpfh.setInputCloud(kp);
    fpfh.setSearchSurface(pc);
    fpfh.setInputNormals(pc);
    fpfh.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
    fpfh.setRadiusSearch(radius_mm);
    pcl::PointCloud<pcl::FPFHSignature33> desc;
    fpfh.compute(desc);
    std::vector<Fpfh> out(desc.size());
    for (std::size_t k = 0; k < desc.size(); ++k)
        std::copy(std::begin(desc[k].histogram), std::end(desc[k].histogram), out[k].begin());
    return out;
}

}  // namespace easyreg::bench
