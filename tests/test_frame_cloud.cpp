// Frame -> point cloud: un-projection through the real table, stride, regions, normals, and
// the noise a plane at a known distance shows.
#include <gtest/gtest.h>

#include <map>

#include <Eigen/Eigenvalues>

#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/sim/simulator.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

// A large square facing the camera at `distance_mm`, nothing else in the scene.
sim::Scenario plane_scenario(double distance_mm) {
    sim::Scenario s;
    s.table.enabled = false;
    s.frames = 1;
    s.T_world_rig_base = Pose::Identity();  // camera = world
    s.T_world_model_base = Pose::Identity();
    s.T_world_model_base.translation() = Vec3(0, 0, distance_mm);
    s.T_world_model_base.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // normal to camera
    s.sensor.material_bias = false;
    s.sensor.flying_pixels = false;
    s.sensor.phase_wrap = false;
    s.sensor.low_signal = false;
    return s;
}

struct PlaneFit {
    Vec3 normal;
    double offset;  // n.p + offset = 0
    double rms;
};

PlaneFit fit_plane(const std::vector<Vec3>& pts) {
    Vec3 c = Vec3::Zero();
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    PlaneFit f;
    f.normal = es.eigenvectors().col(0);
    f.offset = -f.normal.dot(c);
    double ss = 0;
    for (const auto& p : pts) ss += std::pow(f.normal.dot(p) + f.offset, 2);
    f.rms = std::sqrt(ss / static_cast<double>(pts.size()));
    return f;
}

TEST(FrameCloud, PlaneResidualMatchesTheConfiguredNoise) {
    const auto& cam = test::ahat_camera();
    for (double sigma_ref : {1.5, 3.0}) {
        auto sc = plane_scenario(500.0);
        sc.sensor.sigma_ref_mm = sigma_ref;
        sc.sensor.sigma_min_mm = 0.0;
        sim::Simulator simulator(test::square_mesh(2000.0), cam, sc);
        const auto f = simulator.render(0).frame;

        FrameCloudParams prm;
        prm.region = SphereRegion{Vec3(0, 0, 500), 250.0};  // the central part of the plane
        const auto fc = frame_to_cloud(f, cam, prm);
        ASSERT_GT(fc.cloud.size(), 30000u);
        const PlaneFit fit = fit_plane(fc.cloud.points);
        EXPECT_NEAR(std::abs(fit.offset), 500.0, 0.1) << "plane distance, mm";
        EXPECT_NEAR(std::abs(fit.normal.z()), 1.0, 1e-4);

        // Predicted residual: depth noise (sd from the sensor model at each pixel's ideal
        // brightness) plus 1 mm quantisation, both along the ray, seen along the normal.
        double predicted_ss = 0;
        for (const auto& px : fc.pixels) {
            const Vec3 ray = cam.pixel_rays()[px.y() * 512 + px.x()].cast<double>();
            const double range = 500.0 / ray.z();
            const double ab = sim::ideal_brightness(sc.sensor, sim::material_by_name("skin").albedo,
                                                    ray.z(), ray.z(), range);
            const double sd = sim::depth_sigma_mm(sc.sensor, ab);
            predicted_ss += (sd * sd + 1.0 / 12.0) * ray.z() * ray.z();
        }
        const double predicted = std::sqrt(predicted_ss / static_cast<double>(fc.pixels.size()));
        EXPECT_NEAR(fit.rms / predicted, 1.0, 0.03)
            << "sigma_ref " << sigma_ref << ": measured " << fit.rms << " mm, predicted " << predicted;
    }
}

TEST(FrameCloud, StrideRegionAndPixelsAreConsistent) {
    const auto& cam = test::ahat_camera();
    auto sc = plane_scenario(400.0);
    sc.sensor.depth_noise = false;
    sim::Simulator simulator(test::square_mesh(2000.0), cam, sc);
    const auto f = simulator.render(0).frame;

    const auto all = frame_to_cloud(f, cam);
    FrameCloudParams strided;
    strided.pixel_stride = 4;
    const auto quarter = frame_to_cloud(f, cam, strided);
    EXPECT_NEAR(static_cast<double>(quarter.cloud.size()) / all.cloud.size(), 1.0 / 16.0, 0.005);
    for (std::size_t i = 0; i < quarter.cloud.size(); i += 101) {
        const auto& px = quarter.pixels[i];
        EXPECT_EQ(px.x() % 4, 0);
        EXPECT_EQ(px.y() % 4, 0);
        const double d = f.depth_at(px.x(), px.y());
        EXPECT_NEAR((quarter.cloud.points[i] - *cam.unproject(px.x(), px.y(), d)).norm(), 0.0, 1e-4);
    }

    BoxRegion box;
    box.T_frame_box.translation() = Vec3(50, 0, 400);
    box.half_extent_mm = Vec3(30, 20, 10);
    FrameCloudParams in_box;
    in_box.region = box;
    const auto boxed = frame_to_cloud(f, cam, in_box);
    ASSERT_GT(boxed.cloud.size(), 100u);
    for (const auto& p : boxed.cloud.points) {
        EXPECT_LE(std::abs(p.x() - 50), 30.0);
        EXPECT_LE(std::abs(p.y()), 20.0);
    }
}

/// A plane 450 mm away tilted 30 degrees about x, and its true normal.
struct TiltedPlane {
    Frame frame;
    Vec3 normal;
};
TiltedPlane tilted_plane(bool depth_noise) {
    auto sc = plane_scenario(450.0);
    sc.sensor.depth_noise = depth_noise;
    sc.T_world_model_base.linear() = Eigen::AngleAxisd(M_PI / 6, Vec3::UnitX()) * sc.T_world_model_base.linear();
    const sim::Simulator simulator(test::square_mesh(2000.0), test::ahat_camera(), sc);
    return {simulator.render(0).frame, sc.T_world_model_base.linear() * Vec3::UnitZ()};
}

double mean_normal_deviation_deg(const PointCloud& cloud, const Vec3& truth) {
    double sum = 0;
    for (const auto& n : cloud.normals) sum += std::acos(std::min(1.0, std::abs(n.dot(truth))));
    return sum / static_cast<double>(cloud.size()) * 180.0 / M_PI;
}

FrameCloudParams grid_normals_near_the_plane() {
    FrameCloudParams prm;
    prm.compute_normals = true;
    prm.pixel_stride = 2;
    prm.region = SphereRegion{Vec3(0, 0, 450), 150};
    return prm;
}

TEST(FrameCloud, GridNormalsFaceTheCameraAndMatchThePlane) {
    const TiltedPlane plane = tilted_plane(false);
    const auto fc = frame_to_cloud(plane.frame, test::ahat_camera(), grid_normals_near_the_plane());
    ASSERT_TRUE(fc.cloud.has_normals());
    for (std::size_t i = 0; i < fc.cloud.size(); ++i)
        EXPECT_LT(fc.cloud.normals[i].dot(fc.cloud.points[i]), 0.0) << "normal faces away";
    // Only 1 mm depth quantisation perturbs these normals.
    EXPECT_LT(mean_normal_deviation_deg(fc.cloud, plane.normal), 6.0) << "mean normal deviation, degrees";
}

TEST(FrameCloud, EveryPixelWithNormalsFromTwoPixelsAwayKeepsTheStrideTwoNormals) {
    // Tracking a small view reads every pixel; its normals must be as good as the stride-2
    // grid's (one pixel apart they are noisier): at the shared pixels they are the same.
    const auto& cam = test::ahat_camera();
    const TiltedPlane plane = tilted_plane(true);
    const FrameCloudParams coarse = grid_normals_near_the_plane();
    FrameCloudParams fine = coarse, fine_one_apart = coarse;
    fine.pixel_stride = fine_one_apart.pixel_stride = 1;
    fine.normal_step_px = 2;
    const auto c = frame_to_cloud(plane.frame, cam, coarse), a = frame_to_cloud(plane.frame, cam, fine),
               one = frame_to_cloud(plane.frame, cam, fine_one_apart);
    ASSERT_GT(a.cloud.size(), 3 * c.cloud.size());
    std::map<std::pair<int, int>, Vec3> at;
    for (std::size_t i = 0; i < a.cloud.size(); ++i) at[{a.pixels[i].x(), a.pixels[i].y()}] = a.cloud.normals[i];
    for (std::size_t i = 0; i < c.cloud.size(); ++i) {
        const auto it = at.find({c.pixels[i].x(), c.pixels[i].y()});
        ASSERT_NE(it, at.end());
        EXPECT_LT((it->second - c.cloud.normals[i]).norm(), 1e-12);
    }
    EXPECT_LT(mean_normal_deviation_deg(a.cloud, plane.normal), 0.7 * mean_normal_deviation_deg(one.cloud, plane.normal))
        << "with the depth noise on";
}

TEST(FrameCloud, RejectsAMismatchedCamera) {
    const auto& cam = test::ahat_camera();
    Frame f = Frame::blank(320, 288);
    EXPECT_THROW((void)frame_to_cloud(f, cam), std::invalid_argument);
}

}  // namespace
}  // namespace easyreg
