// Region-specific depth correction, its files, and the field of view of camera models.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "easyreg/core/camera_fov.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

struct BiasCase {
    PointCloud measured;       // camera frame, the surface as the sensor reads it
    std::vector<Vec3> tool;    // ground truth, traced on the true surface
    Pose T_true_measured;      // what the correction should recover
    SphereRegion region;
};

const BiasCase& spine_with_bias() {
    static const BiasCase c = [] {
    TriangleMesh mesh = read_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
    orient_outward(mesh);
    SamplingParams dense;
    dense.points = 40000;  // about AHAT's point spacing at half a metre
    dense.oversample = 2;
    const PointCloud surface = prepare_model_from_mesh(mesh, dense).cloud;
    SamplingParams traced;
    traced.points = 400;
    traced.seed = 9;
    const PointCloud tool_sample = prepare_model_from_mesh(mesh, traced).cloud;
    Pose T_camera_model = Pose::Identity();
    T_camera_model.linear() = Eigen::AngleAxisd(0.3, Vec3(1, 0, 0)).toRotationMatrix();
    const Vec3 centre = bounding_box(surface.points).center();
    T_camera_model.translation() = Vec3(0, 0, 500) - T_camera_model.linear() * centre;
    BiasCase c;
    c.region = {Vec3(0, 0, 500), 60.0};
    // The sensor's error: 4 mm too far along the optical axis and 1.5 deg of tilt about the
    // region centre (a plane offset and tilt).
    Pose T_measured_true = Pose::Identity();
    T_measured_true.linear() = Eigen::AngleAxisd(1.5 * M_PI / 180, Vec3(1, 0.5, 0).normalized()).toRotationMatrix();
    T_measured_true.translation() = c.region.center_mm - T_measured_true.linear() * c.region.center_mm + Vec3(0, 0, 4.0);
    c.T_true_measured = T_measured_true.inverse();
    for (std::size_t i = 0; i < surface.size(); ++i) {
        const Vec3 p = T_camera_model * surface.points[i];
        if ((T_camera_model.linear() * surface.normals[i]).dot(p) < 0) c.measured.points.push_back(T_measured_true * p);
    }
    std::mt19937_64 rng(5);
    std::normal_distribution<double> tracker_noise(0.0, 0.1);  // an optical tracker's tip
    for (std::size_t i = 0; i < tool_sample.size(); ++i) {
        const Vec3 p = T_camera_model * tool_sample.points[i];
        if ((T_camera_model.linear() * tool_sample.normals[i]).dot(p) < 0)
            c.tool.push_back(p + Vec3(tracker_noise(rng), tracker_noise(rng), tracker_noise(rng)));
    }
    return c;
    }();
    return c;
}

TEST(DepthCorrection, RecoversAPlaneOffsetAndTiltWithinTheRegion) {
    const BiasCase& c = spine_with_bias();
    DepthCorrectionParams paper;  // the paper's rigid R, t: the error here is a tilt
    paper.fit_rotation = true;
    const DepthCorrectionFit fit = fit_depth_correction(c.measured, c.tool, c.region, paper);
    ASSERT_GE(fit.paired, 30);
    // The measured points of the region land within 0.2 mm (RMS) of where the truth puts them.
    double ss = 0.0;
    int n = 0;
    for (const auto& m : c.measured.points)
        if (region_contains(c.region, m)) {
            ss += (fit.correction.T_corrected_measured * m - c.T_true_measured * m).squaredNorm();
            ++n;
        }
    ASSERT_GT(n, 1000);
    EXPECT_LT(std::sqrt(ss / n), 0.2);
    EXPECT_GT(fit.reduction, 0.77) << fit.before.median_mm() << " -> " << fit.after.median_mm();
    std::cout << fit.paired << " tool points; RMS residual error " << std::sqrt(ss / n) << " mm; median "
              << fit.before.median_mm() << " -> " << fit.after.median_mm() << " mm\n";
    // Outside the region nothing moves.
    const PointCloud corrected = apply_depth_correction(fit.correction, c.measured);
    for (std::size_t i = 0; i < corrected.size(); ++i)
        if (!region_contains(c.region, c.measured.points[i])) ASSERT_EQ(corrected.points[i], c.measured.points[i]);
}

TEST(DepthCorrection, RefusesTooFewOrCollinearPoints) {
    const BiasCase& c = spine_with_bias();
    std::vector<Vec3> two;
    for (const auto& L : c.tool)
        if (two.size() < 2 && region_contains(c.region, L)) two.push_back(L);
    ASSERT_EQ(two.size(), 2u);
    DepthCorrectionParams paper;
    paper.fit_rotation = true;
    EXPECT_THROW((void)fit_depth_correction(c.measured, two, c.region, paper), std::invalid_argument);
    std::vector<Vec3> line;
    for (int i = 0; i < 10; ++i) line.push_back(c.measured.points[0] + Vec3(i * 0.01, 0, 0));
    EXPECT_THROW((void)fit_depth_correction(c.measured, line, {}, paper), std::invalid_argument);
}

TEST(DepthCorrectionFiles, RoundTripAndClearErrors) {
    test::TempDir dir;
    const BiasCase& c = spine_with_bias();
    const DepthCorrectionFit fit = fit_depth_correction(c.measured, c.tool, c.region);
    save_depth_correction(dir / "c.json", fit);
    const DepthCorrection back = load_depth_correction(dir / "c.json");
    EXPECT_TRUE(back.T_corrected_measured.isApprox(fit.correction.T_corrected_measured, 1e-12));
    ASSERT_TRUE(std::holds_alternative<SphereRegion>(back.region));
    EXPECT_EQ(std::get<SphereRegion>(back.region).radius_mm, 60.0);

    std::ofstream(dir / "bad.json") << R"({"format": "easyreg-depth-correction", "T_corrected_measured": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "region": {"type": "everywhere"}})";
    try {
        (void)load_depth_correction(dir / "bad.json");
        FAIL() << "a scaled matrix is not a rigid correction";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("rigid"), std::string::npos) << e.what();
    }
    std::ofstream(dir / "p.csv") << "# traced 2026-12-13\nx,y,z\n1,2,3\n# a comment\n\n4;5;6\n";
    EXPECT_EQ(read_tool_points_csv(dir / "p.csv").size(), 2u);
    std::ofstream(dir / "r.json") << R"({"format": "easyreg-depth-correction", "T_corrected_measured": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "region": {"type": "sphere", "center_mm": [0, 0, 500], "radius_mm": -5}})";
    EXPECT_THROW((void)load_depth_correction(dir / "r.json"), InputError);
    std::ofstream(dir / "q.csv") << "1,2,3\n4,5\n";
    try {
        (void)read_tool_points_csv(dir / "q.csv");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("q.csv:2"), std::string::npos) << e.what();
    }
}

TEST(FieldOfView, RealAhatTableAndAPinhole) {
    const FieldOfView ahat = field_of_view(test::ahat_camera());
    // This device's table: the data's README measured -59.9 ... +58.6 deg across the centre
    // row (the paper reports 126.8 x 126.6 deg for its own device).
    EXPECT_NEAR(ahat.horizontal_deg, 118.5, 0.5);
    EXPECT_NEAR(ahat.vertical_deg, 118.5, 1.0);
    std::cout << "AHAT table: " << ahat.horizontal_deg << " x " << ahat.vertical_deg << " deg\n";
    // A distortion-free pinhole: 2·atan(((w − 1)/2)/fx) between the outermost pixel centres.
    PinholeIntrinsics in;
    in.width = 640, in.height = 480, in.fx = in.fy = 500.0, in.cx = 319.5, in.cy = 239.5;
    const PinholeCamera pin(in);
    const FieldOfView f = field_of_view(pin);
    EXPECT_NEAR(f.horizontal_deg, 2 * std::atan(319.5 / 500.0) * 180 / M_PI, 1e-3);
    EXPECT_NEAR(f.vertical_deg, 2 * std::atan(239.5 / 500.0) * 180 / M_PI, 1e-3);
}

}  // namespace
}  // namespace easyreg
