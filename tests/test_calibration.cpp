// Checkerboard intrinsics on real photographs no one here made: OpenCV's stereo sample set
// (Debian's opencv-doc), 9x6 inner corners.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "easyreg/calibration/extrinsics.hpp"
#include "easyreg/calibration/intrinsics.hpp"
#include "easyreg/io/image_io.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

const std::filesystem::path kSamples = "/usr/share/doc/opencv-doc/examples/data";

std::vector<GrayImage> sample_images(const char* side) {
    std::vector<GrayImage> out;
    if (!std::filesystem::exists(kSamples / "left01.jpg")) {
        ADD_FAILURE() << "OpenCV's sample images missing: apt-get install opencv-doc (scripts/install-deps.sh)";
        return out;
    }
    for (int i = 1; i <= 14; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "%s%02d.jpg", side, i);
        if (std::filesystem::exists(kSamples / name)) out.push_back(read_gray_image(kSamples / name));
    }
    return out;
}
std::vector<GrayImage> left_images() { return sample_images("left"); }

TEST(Intrinsics, MatchesOpenCvOnItsStereoSampleSet) {
    const auto images = left_images();
    ASSERT_EQ(images.size(), 13u);  // the package ships left01-09 and left11-14
    IntrinsicsParams p;
    p.eval_fraction = 0.0;
    p.fix_aspect_ratio = true;  // as OpenCV's published result for this set (flags: 2)
    p.reject_outliers = false;  // every image, as the published result
    const IntrinsicsResult r = calibrate_intrinsics(images, {9, 6, 25.0}, p);
    ASSERT_EQ(r.calibration_images, 13);
    // cv::calibrateCamera directly on the same corners gives the same camera.
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (const auto& im : r.images) {
        std::vector<cv::Point3f> o;
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 9; ++x) o.emplace_back(x * 25.0f, y * 25.0f, 0.0f);
        std::vector<cv::Point2f> c;
        for (const auto& q : im.corners) c.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
        obj.push_back(o);
        img.push_back(c);
    }
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), d;
    std::vector<cv::Mat> rv, tv;
    const double rms = cv::calibrateCamera(obj, img, cv::Size(640, 480), K, d, rv, tv, cv::CALIB_FIX_ASPECT_RATIO);
    EXPECT_NEAR(r.opencv_rms_px, rms, 0.01);
    EXPECT_NEAR(r.camera.fx, K.at<double>(0, 0), 0.01);
    EXPECT_NEAR(r.camera.cx, K.at<double>(0, 2), 0.01);
    // OpenCV's published result for this set (left_intrinsics.yml): fx = fy = 535.92,
    // cx = 342.28, cy = 235.57, RMS 0.393 px.
    EXPECT_NEAR(r.camera.fx, 535.92, 0.01 * 535.92);
    EXPECT_NEAR(r.camera.fy, r.camera.fx, 1e-9);
    EXPECT_NEAR(r.camera.cx, 342.28, 3.0);
    EXPECT_NEAR(r.camera.cy, 235.57, 3.0);
    EXPECT_NEAR(r.opencv_rms_px, 0.393, 0.05);
    std::cout << "ours: fx " << r.camera.fx << " cx " << r.camera.cx << " cy " << r.camera.cy << " rms "
              << r.opencv_rms_px << "; per image " << r.calibration_mean_px << " ± " << r.calibration_sd_px << " px\n";
}

TEST(Intrinsics, HeldOutImagesAreEvaluatedAndBadOnesRejectedWithAReason) {
    auto images = left_images();
    GrayImage blank{"blank.png", 640, 480, std::vector<std::uint8_t>(640 * 480, 128)};
    images.push_back(blank);
    // A stray image of another size first: rejected, and the other images still calibrate.
    images.insert(images.begin(), GrayImage{"small.png", 320, 240, std::vector<std::uint8_t>(320 * 240, 128)});
    IntrinsicsParams p;  // 30 % held out
    p.reject_outliers = false;  // the split's counts; outlier rejection is tested on AHAT frames
    const IntrinsicsResult r = calibrate_intrinsics(images, {9, 6, 25.0}, p);
    EXPECT_EQ(r.evaluation_images, 3);  // floor(0.3 × 13)
    EXPECT_EQ(r.calibration_images, 10);
    EXPECT_GT(r.evaluation_mean_px, 0.05);
    EXPECT_LT(r.evaluation_mean_px, 1.5);
    EXPECT_NE(r.images.front().rejected_reason.find("differs"), std::string::npos) << r.images.front().rejected_reason;
    EXPECT_FALSE(r.images.back().found);
    EXPECT_NE(r.images.back().rejected_reason.find("not found"), std::string::npos);
    // A board that is not there at all is an error that says so.
    try {
        (void)calibrate_intrinsics({blank, blank, blank, blank}, {9, 6, 25.0}, p);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("found in 0 of 4"), std::string::npos) << e.what();
    }
}

TEST(Extrinsics, AgreesWithStereoCalibrateOnTheSamplePairs) {
    // The left camera plays RGB, the right one AHAT: T_ahat_rgb is the stereo pair's R, T.
    const auto left = sample_images("left"), right = sample_images("right");
    ASSERT_EQ(left.size(), right.size());
    const ChessboardSpec board{9, 6, 25.0};
    IntrinsicsParams p;
    p.eval_fraction = 0.0;
    const PinholeIntrinsics kl = calibrate_intrinsics(left, board, p).camera;
    const PinholeIntrinsics kr = calibrate_intrinsics(right, board, p).camera;
    std::vector<StereoView> views;
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> il, ir;
    for (std::size_t i = 0; i < left.size(); ++i) {
        const auto a = detect_chessboard(left[i], board), b = detect_chessboard(right[i], board);
        if (!a || !b) continue;
        views.push_back({*a, *b});
        std::vector<cv::Point3f> o;
        for (const auto& X : chessboard_points(board)) o.emplace_back(X.x(), X.y(), X.z());
        obj.push_back(o);
        std::vector<cv::Point2f> pa, pb;
        for (const auto& q : *a) pa.emplace_back(q.x(), q.y());
        for (const auto& q : *b) pb.emplace_back(q.x(), q.y());
        il.push_back(pa);
        ir.push_back(pb);
    }
    ASSERT_GE(views.size(), 10u);
    const ExtrinsicsResult r = calibrate_extrinsics(kl, kr, board, views);
    auto K = [](const PinholeIntrinsics& c) -> cv::Mat { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1); };
    auto D = [](const PinholeIntrinsics& c) -> cv::Mat { return cv::Mat(std::vector<double>(c.distortion.begin(), c.distortion.end()), true); };
    cv::Mat Kl = K(kl), Dl = D(kl), Kr = K(kr), Dr = D(kr), R, T, E, F;
    cv::stereoCalibrate(obj, il, ir, Kl, Dl, Kr, Dr, cv::Size(640, 480), R, T, E, F, cv::CALIB_FIX_INTRINSIC);
    Eigen::Matrix3d Rcv;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Rcv(i, j) = R.at<double>(i, j);
    const Vec3 Tcv(T.at<double>(0), T.at<double>(1), T.at<double>(2));
    const double rot = rotation_angle_deg(r.T_ahat_rgb.linear() * Rcv.transpose());
    const double trans = (r.T_ahat_rgb.translation() - Tcv).norm() / Tcv.norm();
    EXPECT_LT(rot, 0.5);
    EXPECT_LT(trans, 0.01);
    EXPECT_LT(r.rmse_rgb_in_ahat_px, 1.0);  // the paper's AHAT rig: 0.832 px
    std::cout << views.size() << " pairs; baseline " << Tcv.norm() << " mm; ours vs stereoCalibrate " << rot << " deg, "
              << 100 * trans << " % of the baseline; RGB corners in the AHAT image " << r.rmse_rgb_in_ahat_px_svd
              << " px (SVD) -> " << r.rmse_rgb_in_ahat_px << " px (joint)\n";
}

TEST(Intrinsics, YamlRoundTripsIntoACameraModel) {
    test::TempDir dir;
    PinholeIntrinsics c;
    c.width = 640, c.height = 480, c.fx = 535.9, c.fy = 536.1, c.cx = 342.3, c.cy = 235.6;
    c.distortion = {-0.27, -0.04, 0.0018, -0.0003, 0.24};
    save_camera_yaml(dir / "cam.yaml", c, {{"rms", 0.39}});
    const PinholeIntrinsics b = read_camera_yaml(dir / "cam.yaml");
    EXPECT_EQ(b.width, 640);
    EXPECT_DOUBLE_EQ(b.fy, 536.1);
    EXPECT_DOUBLE_EQ(b.distortion[4], 0.24);
    // OpenCV's own sample output reads too.
    const PinholeIntrinsics s = read_camera_yaml(kSamples / "left_intrinsics.yml");
    EXPECT_NEAR(s.fx, 535.9157, 1e-3);
}

}  // namespace
}  // namespace easyreg

// ---- Simulated AHAT reflectivity frames of a chessboard, through the real unit-ray table ----

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "easyreg/io/camera_io.hpp"
#include "easyreg/core/image.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/core/rigid_fit.hpp"
#include "easyreg/sim/simulator.hpp"

namespace easyreg {
namespace {

/// Frames of a 10 x 7-square, 30 mm board held in front of the AHAT camera at `poses` poses
/// (tilted up to ±35°, 280–420 mm away, spread over the central field), rendered with the
/// full sensor model. The camera sits at the world origin; nothing else is in view.
std::vector<Frame> board_frames(int poses, std::uint64_t seed, const CameraModel& camera = test::ahat_camera()) {
    const TriangleMesh far_away = test::square_mesh(1.0);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> tilt(-35.0, 35.0), spin(-20.0, 20.0), dist(280.0, 440.0), shift(-0.3, 0.3);
    std::vector<Frame> frames;
    for (int k = 0; k < poses; ++k) {
        sim::Scenario sc;
        sc.frames = 1;
        sc.seed = seed + static_cast<std::uint64_t>(k);
        sc.table.enabled = false;
        sc.T_world_model_base = Pose::Identity();
        sc.T_world_model_base.translation() = Vec3(0, 0, -5000);  // the "anatomy" is behind the camera
        sim::Board b;
        const double d = dist(rng);
        b.T_world_board.translation() = Vec3(shift(rng) * d, shift(rng) * d, d);
        b.T_world_board.linear() = (Eigen::AngleAxisd(M_PI, Vec3::UnitX()) *  // printed side faces the camera
                                    Eigen::AngleAxisd(tilt(rng) * M_PI / 180, Vec3::UnitX()) *
                                    Eigen::AngleAxisd(tilt(rng) * M_PI / 180, Vec3::UnitY()) *
                                    Eigen::AngleAxisd(spin(rng) * M_PI / 180, Vec3::UnitZ()))
                                       .toRotationMatrix();
        sc.boards.push_back(b);
        const sim::Simulator simulator(far_away, camera, sc);
        Frame f = simulator.render(0).frame;
        f.sequence = static_cast<std::uint64_t>(k);
        f.host_ticks = k * 222222;
        frames.push_back(std::move(f));
    }
    return frames;
}

/// Runs the easyreg binary; `code` is pclose's status (0: exit 0).
std::string run_binary(const std::string& args, int& code) {
    FILE* p = popen((std::string(EASYREG_BINARY) + " " + args + " 2>&1").c_str(), "r");
    std::string out;
    char buf[4096];
    while (p)
        if (const std::size_t n = fread(buf, 1, sizeof buf, p); n > 0) out.append(buf, n);
        else break;
    code = p ? pclose(p) : -1;
    return out;
}

/// Angle (deg) between the fitted model's ray and the table's at pixels within `field_deg` of
/// the optical axis (median, max), after the best rotation between the two camera frames: an
/// intrinsic calibration fixes the camera frame only up to where it puts the optical axis, and
/// the extrinsics that follow carry that rotation.
std::pair<double, double> ray_error_deg(const CameraModel& fitted, double field_deg,
                                        const CameraModel& table = test::ahat_camera()) {
    std::vector<Vec3> a_rays, b_rays;
    for (int v = 8; v < table.height(); v += 8)
        for (int u = 8; u < table.width(); u += 8) {
            const auto a = table.ray(u, v);
            if (!a || std::acos(std::clamp(a->z(), -1.0, 1.0)) * 180 / M_PI > field_deg) continue;
            const auto b = fitted.ray(u, v);
            if (!b) return {180.0, 180.0};
            a_rays.push_back(*a);
            b_rays.push_back(*b);
        }
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < a_rays.size(); ++i) H += b_rays[i] * a_rays[i].transpose();
    const Eigen::Matrix3d R = rotation_from_cross_covariance(H);  // fitted frame -> table frame
    std::vector<double> err;
    for (std::size_t i = 0; i < a_rays.size(); ++i)
        err.push_back(std::acos(std::clamp(a_rays[i].dot(R * b_rays[i]), -1.0, 1.0)) * 180 / M_PI);
    std::sort(err.begin(), err.end());
    return {err[err.size() / 2], err.back()};
}

TEST(SimulatedAhatChessboard, APinholeLensIsRecoveredFromItsReflectivityFrames) {
    // A camera the pinhole model describes exactly: the simulated reflectivity frames, the
    // detector and the calibration together must give its rays back.
    PinholeIntrinsics k;
    k.width = 512, k.height = 512, k.fx = 250, k.fy = 250, k.cx = 256, k.cy = 256;
    k.distortion = {-0.2, 0.05, 0, 0, 0};
    const PinholeCamera truth(k);
    std::vector<GrayImage> images;
    for (const auto& f : board_frames(24, 11, truth))
        images.push_back(normalise_active_brightness(f.active_brightness, f.width, f.height, "board"));
    IntrinsicsParams ip;
    ip.eval_fraction = 0;
    const auto r = calibrate_intrinsics(images, ChessboardSpec{9, 6, 30.0}, ip);
    const auto [median30, max30] = ray_error_deg(PinholeCamera(r.camera), 30.0, truth);
    std::cout << "pinhole truth: fx " << r.camera.fx << " cx " << r.camera.cx << " cy " << r.camera.cy << ", "
              << r.calibration_images << " boards, RMS " << r.opencv_rms_px << " px; rays within 30 deg: median "
              << median30 << " max " << max30 << " deg\n";
    EXPECT_GE(r.calibration_images, 22);
    EXPECT_NEAR(r.camera.fx, 250.0, 1.0);
    EXPECT_LT(r.opencv_rms_px, 0.35);
    EXPECT_LT(median30, 0.02);
    EXPECT_LT(max30, 0.1);
}

TEST(SimulatedAhatChessboard, IntrinsicsFromAnAhatRecordingThroughTheCli) {
    test::TempDir dir;
    const auto rec = dir / "board.ereg";
    {
        RecordingWriter w(rec, test::ahat_camera());
        for (const auto& f : board_frames(36, 11)) w.append(f);
        w.close();
    }
    // As a user calibrates the AHAT camera: a recording of the board, `calibrate intrinsics
    // --recording`, the camera YAML that every --camera accepts.
    int code = 0;
    std::string out = run_binary("calibrate intrinsics --recording '" + rec.string() +
                                     "' --board 9x6 --square-mm 30 --eval-fraction 0.3 --json '" +
                                     (dir / "report.json").string() + "' -o '" + (dir / "ahat.yaml").string() + "'",
                                 code);
    ASSERT_EQ(code, 0) << out;
    std::ifstream in(dir / "report.json");
    const auto report = nlohmann::json::parse(in);
    EXPECT_GE(report["calibration"]["images"].get<int>() + report["evaluation"]["images"].get<int>(), 22) << out;
    EXPECT_LT(report["evaluation"]["mean_px"].get<double>(), 0.5) << out;
    const auto fitted = load_camera(dir / "ahat.yaml");
    const auto [median30, max30] = ray_error_deg(*fitted, 30.0);
    const auto [median45, max45] = ray_error_deg(*fitted, 45.0);
    std::cout << "pinhole fit of the AHAT table: within 30 deg median " << median30 << " max " << max30
              << " deg; within 45 deg median " << median45 << " max " << max45 << " deg\n";
    // The bound: the fitted model reproduces the table's rays to 0.1 deg over the
    // central field (here: within 30 deg of the axis, where the boards were).
    EXPECT_LT(median30, 0.05);
    EXPECT_LT(max30, 0.1);

    // The fisheye model: the same bound, and it holds further out.
    out = run_binary("calibrate intrinsics --recording '" + rec.string() +
                         "' --board 9x6 --square-mm 30 --camera-model fisheye --eval-fraction 0.3 -o '" +
                         (dir / "ahat_fisheye.yaml").string() + "'",
                     code);
    ASSERT_EQ(code, 0) << out;
    const auto fisheye = load_camera(dir / "ahat_fisheye.yaml");
    EXPECT_EQ(fisheye->kind(), "fisheye");
    const auto [f_median30, f_max30] = ray_error_deg(*fisheye, 30.0);
    const auto [f_median45, f_max45] = ray_error_deg(*fisheye, 45.0);
    std::cout << "fisheye fit of the AHAT table: within 30 deg median " << f_median30 << " max " << f_max30
              << " deg; within 45 deg median " << f_median45 << " max " << f_max45 << " deg\n" << out;
    EXPECT_LT(f_median30, 0.05);
    EXPECT_LT(f_max30, 0.1);
    EXPECT_LT(f_max45, 0.25);
}

}  // namespace
}  // namespace easyreg

#include "easyreg/core/depth_accuracy.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/core/frame_cloud.hpp"

namespace easyreg {
namespace {

/// A plain plate 400 mm in front of the camera whose surface reads 3 mm too far plus 0.01 mm
/// per mm along x (a tilt), with three 30 mm tape patches at x = -90, 0, 90 that read true (the
/// paper's reference), rendered through the real unit-ray table with the full sensor model.
void write_plate_recording(const std::filesystem::path& rec) {
    const TriangleMesh far_away = test::square_mesh(1.0);
    RecordingWriter w(rec, test::ahat_camera());
    for (int k = 0; k < 8; ++k) {
        sim::Scenario sc;
        sc.frames = 1;
        sc.seed = 100 + static_cast<std::uint64_t>(k);
        sc.table.enabled = false;
        sc.T_world_model_base.translation() = Vec3(0, 0, -5000);
        sim::Board b;
        b.checker = false;
        b.squares_x = 12, b.squares_y = 6;  // a 360 x 180 mm plate (+ border)
        b.T_world_board.translation() = Vec3(0, 0, 400);
        b.T_world_board.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
        b.depth_bias_mm = 3.0;
        b.bias_slope = 0.01;
        for (double x : {-90.0, 0.0, 90.0}) b.tape.push_back({x, 0.0, 30.0});
        sc.boards.push_back(b);
        const sim::Simulator simulator(far_away, test::ahat_camera(), sc);
        w.append(simulator.render(0).frame);
    }
    w.close();
}

TEST(DepthAccuracy, RetroReflectivePatchesRecoverAKnownOffsetAndTilt) {
    test::TempDir dir;
    const auto rec = dir / "plate.ereg";
    write_plate_recording(rec);
    // Through the CLI, as a user evaluates a recording.
    int code = 0;
    const std::string out = run_binary("eval depth-accuracy '" + rec.string() + "' --json '" + (dir / "acc.json").string() +
                                           "' --plot '" + (dir / "acc.svg").string() + "'",
                                       code);
    ASSERT_EQ(code, 0) << out;
    std::cout << out;
    std::ifstream in(dir / "acc.json");
    const auto j = nlohmann::json::parse(in);
    ASSERT_EQ(j["patches"].size(), 3u) << out;
    EXPECT_TRUE(std::filesystem::exists(dir / "acc.svg"));
    for (const auto& patch : j["patches"]) {
        const Vec3 c(patch["centre_mm"][0].get<double>(), patch["centre_mm"][1].get<double>(),
                     patch["centre_mm"][2].get<double>());
        // The range error along the ray, seen along the plate's normal (the camera's z here).
        const double along_ray = 3.0 + 0.01 * c.x();
        const double expected = along_ray * c.normalized().z();
        EXPECT_NEAR(patch["median_mm"].get<double>(), expected, 0.2) << "patch at x = " << c.x();
        EXPECT_GT(patch["n"].get<int>(), 500);
        EXPECT_EQ(patch["frames"].get<int>(), 8);
    }
}

}  // namespace
}  // namespace easyreg

namespace easyreg {
namespace {

TEST(DepthAccuracy, DepthCorrectionFromToolPointsRemovesTheOffsetAndTilt) {
    test::TempDir dir;
    const auto rec = dir / "plate.ereg";
    write_plate_recording(rec);
    // Tool points traced on the true plate (z = 400 mm), off the tape.
    {
        std::ofstream csv(dir / "points.csv");
        for (double x = -150; x <= 150; x += 25)
            for (double y = -75; y <= 75; y += 25)
                if (std::abs(y) > 20 || std::fmod(std::abs(x) + 45.0, 90.0) > 40.0) csv << x << "," << y << ",400\n";
    }
    int code = 0;
    const std::string out = run_binary("calibrate depth-correction --recording '" + rec.string() + "' --tool-points '" +
                                           (dir / "points.csv").string() + "' -o '" + (dir / "c.json").string() + "'",
                                       code);
    ASSERT_EQ(code, 0) << out;
    const DepthCorrection corr = load_depth_correction(dir / "c.json");
    // The corrected plate against the true plane, over the plate away from the tape.
    RecordingReader reader(rec);
    const auto f = reader.next();
    ASSERT_TRUE(f);
    FrameCloudParams fp;
    const PointCloud measured = frame_to_cloud(f->frame, reader.camera(), fp).cloud;
    const PointCloud corrected = apply_depth_correction(corr, measured);
    std::vector<double> before, after;
    for (std::size_t i = 0; i < measured.size(); ++i) {
        const Vec3& m = measured.points[i];
        if (std::abs(m.x()) > 150 || std::abs(m.y()) > 75 || std::abs(m.z() - 400) > 20) continue;
        if (std::abs(m.y()) < 25 && std::fmod(std::abs(m.x()) + 45.0, 90.0) > 35.0) continue;  // near tape
        before.push_back(m.z() - 400.0);
        after.push_back(corrected.points[i].z() - 400.0);
    }
    ASSERT_GT(before.size(), 2000u);
    std::sort(before.begin(), before.end());
    std::sort(after.begin(), after.end());
    const double median_before = before[before.size() / 2], median_after = after[after.size() / 2];
    std::cout << "plate error median: before " << median_before << " mm, after " << median_after << " mm\n" << out;
    EXPECT_GT(median_before, 2.5);
    EXPECT_LT(std::abs(median_after), 0.2);
}

}  // namespace
}  // namespace easyreg
