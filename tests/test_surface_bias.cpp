// The surface map of what the depth correction leaves: the kernel mean of the tool points'
// residuals near each model point, shrunk to 0 where samples are few, 0 out of reach; and the
// dense form, every pixel's range error against the model placed at a pose. What it buys the
// tracked pose on the served path is held by tests/test_every_anatomy.cpp's bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "easyreg/registration/surface_bias.hpp"

namespace easyreg {
namespace {

PointCloud plane_grid(double step_mm, int n) {
    PointCloud c;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            c.points.emplace_back(i * step_mm, j * step_mm, 0.0);
            c.normals.emplace_back(0, 0, 1);
        }
    return c;
}

TEST(SurfaceBias, MapsEachResidualOntoTheSurfaceNearItAndNothingElsewhere) {
    const PointCloud model = plane_grid(2.0, 60);  // 120 mm square
    std::vector<Vec3> at;
    std::vector<double> mm;
    for (int k = 0; k < 25; ++k) {  // a dense patch reading 2 mm too far around (20, 20) ...
        at.emplace_back(10.0 + 4.0 * (k % 5), 10.0 + 4.0 * (k / 5), 0.0);
        mm.push_back(2.0);
    }
    at.emplace_back(90.0, 90.0, 0.0);  // ... and one lone sample of -1.5 mm at (90, 90)
    mm.push_back(-1.5);
    const SurfaceBiasParams p{6.0, 15.0, 0.5};  // kernel, reach, prior: stated here, not the defaults
    const auto map = surface_bias_map(model, at, mm, p);
    auto value_at = [&](double x, double y) { return map[static_cast<std::size_t>(std::lround(x / 2.0) * 60 + std::lround(y / 2.0))]; };
    EXPECT_NEAR(value_at(18, 18), 2.0, 0.15);   // many samples near: their value
    EXPECT_NEAR(value_at(90, 90), -1.0, 0.01);  // one sample on the point: shrunk by the prior, 1 / (1 + 0.5)
    EXPECT_GT(value_at(96, 90), -1.0);          // fades with distance ...
    EXPECT_LT(value_at(96, 90), -0.3);
    EXPECT_EQ(value_at(60, 60), 0.0f);          // ... and is 0 beyond reach (15 mm)
    EXPECT_EQ(value_at(44, 10), 0.0f);  // 18 mm from the patch's edge
}

TEST(SurfaceBias, RefusesSamplesWithoutTheirResiduals) {
    EXPECT_THROW((void)surface_bias_map(plane_grid(2.0, 3), {Vec3::Zero()}, {}), std::invalid_argument);
}

/// A plane 120 mm square facing the camera 500 mm away: model z = 0, normals +z, the model's
/// +z towards the camera.
Pose plane_facing_camera() {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
    T.translation() = Vec3(-60.0, 60.0, 500.0);
    return T;
}

/// Where the ray through model point `q` (model frame) reads `error_mm` too far.
Vec3 read_too_far(const Pose& T_camera_model, const Vec3& q_model, double error_mm) {
    const Vec3 q = T_camera_model * q_model;
    return q + error_mm * q.normalized();
}

TEST(SurfaceBias, EachPixelsRangeErrorIsReadAlongItsRayAtTheModelsPlane) {
    const IcpTarget model(plane_grid(2.0, 60));
    const Pose T_camera_model = plane_facing_camera();
    PointCloud scene;
    std::vector<double> truth;
    for (int i = 5; i < 55; i += 7)
        for (int j = 5; j < 55; j += 7) {
            const double error_mm = i < 30 ? 2.0 : -1.0;  // the left half reads too far, the right too near
            scene.points.push_back(read_too_far(T_camera_model, Vec3(i * 2.0 + 0.7, j * 2.0 + 0.3, 0.0), error_mm));
            truth.push_back(error_mm);
        }
    scene.points.emplace_back(0.0, 0.0, 480.0);  // 20 mm off the plane: no model point within 5 mm
    const SurfaceSamples s = surface_residuals(model, scene, T_camera_model, Region{});
    ASSERT_EQ(s.mm.size(), truth.size());
    for (std::size_t k = 0; k < truth.size(); ++k) {
        EXPECT_NEAR(s.mm[k], truth[k], 1e-9);
        EXPECT_NEAR(s.at_model[k].z(), 0.0, 1e-9) << "sampled where the ray meets the plane";
    }
    // Outside the region, or rays more oblique to the plane than min_cos: not sampled.
    EXPECT_TRUE(surface_residuals(model, scene, T_camera_model, Region{SphereRegion{Vec3(0, 0, 0), 100.0}}).mm.empty());
    const std::size_t facing = surface_residuals(model, scene, T_camera_model, Region{}, 5.0, 0.995).mm.size();
    EXPECT_GT(facing, 0u);
    EXPECT_LT(facing, truth.size());
}

TEST(SurfaceBias, TheDenseMapAveragesManyNoisySamplesAndSaysNothingBeyondReach) {
    const IcpTarget model(plane_grid(2.0, 60));
    SurfaceSamples s;
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 1.5);  // one pixel's noise, larger than the field
    std::uniform_real_distribution<double> in_patch(10.0, 70.0);
    for (int k = 0; k < 20000; ++k) {
        const Vec3 at(in_patch(rng), in_patch(rng), 0.0);
        s.at_model.push_back(at);
        s.mm.push_back((at.x() < 40.0 ? 1.0 : -0.5) + noise(rng));
    }
    SurfaceBiasParams p;
    p.dense_kernel_mm = 3.0;
    p.dense_reach_mm = 6.0;
    const auto map = dense_surface_bias_map(model, s, p).mm;
    auto value_at = [&](double x, double y) { return map[static_cast<std::size_t>(std::lround(x / 2.0) * 60 + std::lround(y / 2.0))]; };
    for (const double y : {20.0, 40.0, 60.0}) {
        EXPECT_NEAR(value_at(24, y), 1.0, 0.2);
        EXPECT_NEAR(value_at(56, y), -0.5, 0.2);
    }
    EXPECT_EQ(value_at(100, 100), 0.0f);  // 30 mm from every sample
    EXPECT_EQ(value_at(78, 40), 0.0f);    // 8 mm beyond the patch, past the 6 mm reach
    EXPECT_THROW((void)dense_surface_bias_map(model, SurfaceSamples{{Vec3::Zero()}, {}, {}}), std::invalid_argument);
}

TEST(SurfaceBias, TheDenseMapHoldsAsFarAsTheViewItWasMeasuredFrom) {
    const IcpTarget model(plane_grid(2.0, 20));
    SurfaceSamples s;
    for (int k = 0; k < 400; ++k) {
        s.at_model.emplace_back(2.0 * (k % 20), 2.0 * (k / 20), 0.0);
        s.mm.push_back(1.5);
        s.ray_model.emplace_back(0.0, 0.0, -1.0);  // seen head-on
    }
    const SurfaceBiasMap map = dense_surface_bias_map(model, s);  // fades from 30 to 60 deg
    ASSERT_EQ(map.seen_model.size(), map.mm.size());
    const std::size_t centre = 10 * 20 + 10;
    EXPECT_NEAR(map.seen_model[centre].z(), -1.0, 1e-9);
    auto ray_at = [](double deg) { return Vec3(std::sin(deg * M_PI / 180.0), 0.0, -std::cos(deg * M_PI / 180.0)); };
    EXPECT_DOUBLE_EQ(map.weight(centre, ray_at(20)), 1.0);
    EXPECT_NEAR(map.weight(centre, ray_at(45)), (std::cos(M_PI / 4) - 0.5) / (std::cos(M_PI / 6) - 0.5), 1e-9);
    EXPECT_DOUBLE_EQ(map.weight(centre, ray_at(70)), 0.0);
    SurfaceBiasMap everywhere;  // the tool points' map says nothing of views: it holds from all
    everywhere.mm.assign(map.mm.size(), 1.0f);
    EXPECT_DOUBLE_EQ(everywhere.weight(centre, ray_at(80)), 1.0);
}

}  // namespace
}  // namespace easyreg
