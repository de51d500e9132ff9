// Our FPFH against PCL's FPFHEstimation (the peer whose variant it reproduces) on a real
// simulated AHAT scene, and against a case worked by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "easyreg/bench/baselines.hpp"
#include "easyreg/bench/registration_trial.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/registration/features.hpp"
#include "easyreg/registration/global_registration.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

double l1(const Fpfh& a, const Fpfh& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.size(); ++i) d += std::fabs(a[i] - b[i]);
    return d;
}

TEST(Fpfh, EqualsPclsEstimatorOnASimulatedSpineScene) {
    TriangleMesh mesh = read_mesh(test::shared_data("spine_lumbar_L1-L5_vhm.ply"));
    orient_outward(mesh);
    const GlobalRegistration reg(prepare_model_from_mesh(mesh).cloud);
    const bench::Trial trial = bench::make_trial(mesh, test::ahat_camera(), {Vec3(20, -10, 150), 450.0, 60.0, -90.0, 3});
    const FeatureCloud scene = reg.describe_scene(trial.scene_camera);
    ASSERT_GT(scene.keypoints.size(), 300u);
    const double radius = reg.params().scene_features.fpfh_radius_mm;
    const auto ours = fpfh_descriptors(scene.cloud, scene.keypoints, radius);
    const auto pcl = bench::pcl_fpfh_descriptors(scene.cloud, scene.keypoints, radius);
    ASSERT_EQ(ours.size(), pcl.size());
    std::vector<double> diffs;
    for (std::size_t k = 0; k < ours.size(); ++k) diffs.push_back(l1(ours[k], pcl[k]));
    // Each descriptor sums to 300; what may differ is float summation order in the weighted
    // sum (measured: at most 1e-4). One pair in another bin would already cost ~0.01.
    EXPECT_LT(*std::max_element(diffs.begin(), diffs.end()), 1e-3);
}

TEST(Fpfh, APlaneHasEveryPairInTheMiddleBins) {
    // Coplanar points with one normal: every pair has f1 = f2 = f3 = 0, the middle of each
    // 11-bin third, so the descriptor is 100 in bins 5, 16 and 27 and 0 elsewhere.
    PointCloud plane;
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 20; ++y) {
            plane.points.emplace_back(2.0 * x, 2.0 * y, 0.0);
            plane.normals.emplace_back(0.0, 0.0, 1.0);
        }
    const auto d = fpfh_descriptors(plane, {210, 0}, 8.0);
    ASSERT_EQ(d.size(), 2u);
    for (const Fpfh& h : d)
        for (int b = 0; b < 33; ++b) EXPECT_NEAR(h[b], (b % 11 == 5) ? 100.0f : 0.0f, 1e-3) << "bin " << b;
}

TEST(Fpfh, ANonFiniteKeypointIsNaNAndNobodysNeighbour) {
    PointCloud c;
    for (int i = 0; i < 10; ++i) {
        c.points.emplace_back(i, 0.5 * i * i, 0.0);
        c.normals.emplace_back(0.0, 0.0, 1.0);
    }
    const auto clean = fpfh_descriptors(c, {0}, 50.0);
    c.points.emplace_back(std::nan(""), 0.0, 0.0);
    c.normals.emplace_back(0.0, 0.0, 1.0);
    const auto d = fpfh_descriptors(c, {0, 10}, 50.0);
    EXPECT_TRUE(std::isnan(d[1][0]));
    EXPECT_LT(l1(d[0], clean[0]), 1e-4);
}

}  // namespace
}  // namespace easyreg
