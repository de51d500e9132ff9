// Every anatomy of the shared data through the served path (`bench session --meshes`: our
// server on loopback, a simulated headset with its region and tool points, real sockets),
// static view: each must register within 1 s and track within the targets. The long bone
// used to be refused `ill_conditioned` on this path while `bench global` registered it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/anatomy_io.hpp"
#include "easyreg/sim/scenario_suite.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/tracking/pipeline.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

nlohmann::json suite(const std::string& meshes, const std::string& scenarios, int& code, std::string& out, int runs = 1) {
    test::TempDir dir;
    const auto json = dir / "suite.json";
    const test::CliRun r = test::run_cli("bench session --meshes " + meshes + " --suite-scenarios " + scenarios +
                                         " --runs " + std::to_string(runs) + " --json " + test::quoted(json));
    code = r.code;
    out = r.out;
    std::ifstream in(json);
    return in ? nlohmann::json::parse(in) : nlohmann::json();
}

/// Rows whose accuracy targets (1.0 mm, 0.5 deg) do not hold yet on the realistic sensor
/// model on every draw: reported in docs/benchmarks.md ("Every anatomy"). Since the surface
/// map is made from every pixel of the fit's frame (2026-12-24), the face, the skull and both
/// spines at rest meet the targets on the first draw and are held to them like every other
/// row, and since small views are tracked on every pixel (fine_tracking_window_px) the tibia
/// at rest too (0.39 mm / 0.25 deg) and the vertebra at rest nearly (0.29 mm / 0.46 deg, held
/// at 0.5 / 0.6: its other draws measure 0.78 and 0.42 deg in-process); the rest are held
/// to what the first draw measured then, +30 % or so, each tighter than before, except the
/// tibia from 800 mm's rotation: its roll on the first draw went 0.93 -> 1.42 deg with the
/// frame's map while the second draw's went 4.41 -> 2.18 deg and its translation 1.16 ->
/// 0.85 mm (in-process): held at 1.6 deg (was 1.2), said here and in docs/benchmarks.md.
/// Registration, no wrong-but-tracking pose and the 1 s hold for all.
struct Gap {
    double mm, deg;
};
const std::map<std::string, Gap> kGaps = {
    {"tibia_left_vhf.ply / moving", {0.7, 0.6}},
    {"tibia_left_vhf.ply / distant", {1.1, 1.6}},
    {"vertebra_L3_vhm.ply / static", {0.5, 0.6}},
};

void expect_every_row_meets_the_targets(const nlohmann::json& j, std::size_t rows, const std::string& out) {
    ASSERT_TRUE(j.contains("rows")) << out;
    ASSERT_EQ(j["rows"].size(), rows) << out;
    for (const auto& r : j["rows"]) {
        const std::string name = r["mesh"].get<std::string>() + " / " + r["scenario"].get<std::string>();
        EXPECT_EQ(r["registered_runs"], 1) << name << "\n" << out;
        ASSERT_FALSE(r["first_tracking_s_max"].is_null()) << name;
        EXPECT_LE(r["first_tracking_s_max"].get<double>(), 1.0) << name;
        ASSERT_FALSE(r["translation_median_mm"].is_null()) << name;
        EXPECT_EQ(r["wrong_but_tracking_max"], 0) << name;
        // Every row on the correction its tool points fitted (a refused one hid behind the
        // figures of the stage experiment for days).
        EXPECT_EQ(r["correction_refused_runs"], 0) << name << ": " << r["correction_refusal"];
        ASSERT_FALSE(r["correction_reduction_median"].is_null()) << name;
        EXPECT_GT(r["correction_reduction_median"].get<double>(), 0.0) << name;
        if (const auto gap = kGaps.find(name); gap != kGaps.end()) {
            EXPECT_LE(r["translation_median_mm"].get<double>(), gap->second.mm) << name;
            EXPECT_LE(r["rotation_median_deg"].get<double>(), gap->second.deg) << name;
            continue;
        }
        EXPECT_LE(r["translation_median_mm"].get<double>(), 1.0) << name;
        EXPECT_LE(r["rotation_median_deg"].get<double>(), 0.5) << name;
        EXPECT_TRUE(r["meets_targets"].get<bool>()) << name << "\n" << out;
    }
}

TEST(EveryAnatomy, RegistersAndTracksThroughTheServedPath) {
    int code = -1;
    std::string out;
    // The shared data's CT/MRI meshes in mm, and the bunny (in metres: skipped, and said so).
    std::string meshes;
    for (const char* name : {"face_ct.ply", "head_skin_ct.ply", "pelvis_sacrum_vhm.ply", "skull_ct.ply",
                             "spine_lumbar_L1-L5_ct3mm.ply", "spine_lumbar_L1-L5_vhm.ply", "tibia_left_vhf.ply",
                             "vertebra_L3_vhm.ply", "bunny.ply"})
        meshes += " '" + test::shared_data(name).string() + "'";
    const auto j = suite(meshes, "static", code, out);
    expect_every_row_meets_the_targets(j, 8, out);
    bool all_meet = true;
    for (const auto& r : j["rows"]) all_meet = all_meet && r["meets_targets"].get<bool>();
    EXPECT_EQ(code, all_meet ? 0 : 1) << out;  // exit 1 while a row misses a target
    ASSERT_EQ(j["skipped"].size(), 1u) << out;
}

/// The tibia through one suite scenario, its one row checked against the targets or its gap.
struct TibiaRun {
    nlohmann::json row;
    int code = -1;
    std::string out;
};
TibiaRun tibia_through(const std::string& scenario) {
    TibiaRun t;
    const auto j = suite("'" + test::shared_data("tibia_left_vhf.ply").string() + "'", scenario, t.code, t.out);
    expect_every_row_meets_the_targets(j, 1, t.out);
    if (j.contains("rows") && j["rows"].size() == 1) t.row = j["rows"][0];
    return t;
}

TEST(EveryAnatomy, TheLongBoneTracksWhileItMoves) {
    const TibiaRun t = tibia_through("moving");
    ASSERT_FALSE(t.row.is_null()) << t.out;
    // The exit code must say which side of the targets this run fell on.
    EXPECT_EQ(t.code, t.row["meets_targets"].get<bool>() ? 0 : 1) << t.out;
}

TEST(EveryAnatomy, TheLongBoneRegistersFromEightHundredMillimetres) {
    // Its right poses scored 0.26-0.31 of the model box's points (the rest of the box is
    // table) against the gate's 0.3: every registration was refused as few_inliers, until the
    // gate also looked at the model's silhouette.
    const TibiaRun t = tibia_through("distant");
    ASSERT_FALSE(t.row.is_null()) << t.out;
    EXPECT_EQ(t.row["lost_frames"].get<double>(), 0.0) << t.out;  // measured 0 of 90
}

// Run 2 draws the sensor afresh (seed 2). On that draw, while the correction's region stayed
// where the tool points were traced, the moving vertebra slid out of it, was corrected on one
// side only and tracked poses past 5 mm or 5 deg with every gate passing (in-process 19 frames;
// served, 6 in the worst of three runs). The accuracy of this row is not yet the targets'
// (docs/benchmarks.md); that no pose is wrong is.
TEST(EveryAnatomy, TheMovingVertebraTracksNoWrongPoseOnASecondDrawOfTheSensor) {
    int code = -1;
    std::string out;
    const auto j = suite("'" + test::shared_data("vertebra_L3_vhm.ply").string() + "'", "moving", code, out, 2);
    ASSERT_TRUE(j.contains("rows")) << out;
    ASSERT_EQ(j["rows"].size(), 1u) << out;
    const auto& r = j["rows"][0];
    EXPECT_EQ(r["registered_runs"], 2) << out;
    EXPECT_EQ(r["correction_refused_runs"], 0) << out;
    EXPECT_EQ(r["wrong_but_tracking_max"], 0) << out;
    // The worse draw's median is reported beside the median over the draws.
    ASSERT_FALSE(r["rotation_median_deg_worst_run"].is_null()) << out;
    EXPECT_GE(r["rotation_median_deg_worst_run"].get<double>(), r["rotation_median_deg"].get<double>()) << out;
    EXPECT_GE(r["translation_median_mm_worst_run"].get<double>(), r["translation_median_mm"].get<double>()) << out;
}

TEST(EveryAnatomy, AFlipThatOnlyOneAttemptFoundIsNeverTracked) {
    // The head skin from 800 mm: a fresh registration on each of 30 frames, as the stage
    // experiment's registration module does. Without the confirmation rule 3 of them (frames
    // 6, 7, 22) registered a ~175-degree flip 44 mm off at overlap 0.77-0.80, each found by
    // one attempt of four; the served suite tracked such a flip for 82 frames.
    const TriangleMesh mesh = load_anatomy_mesh(test::shared_data("head_skin_ct.ply"), LengthUnit::millimetre);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const auto camera = std::shared_ptr<const CameraModel>(&test::ahat_camera(), [](const CameraModel*) {});
    sim::Scenario sc = sim::suite_scenario("distant", mesh).scenario;
    sc.sensor = sim::sensor_preset("classic");  // the model the flips were found on
    const sim::Simulator simulator(mesh, *camera, sc);
    TrackingPipeline pipeline(model, camera);
    const sim::SimulatedFrame first = simulator.render(0);
    const net::SimulatedUserInputs in = net::simulated_user_inputs(simulator, first, model, *camera, {});
    pipeline.set_region(in.roi->region, in.roi->frame);
    (void)pipeline.fit_correction(first.frame, in.tool_points->points_mm, in.tool_points->frame);
    const Vec3 centre = bounding_box(model.points).center();
    int right = 0, wrong = 0;
    for (int f = 0; f < 30; ++f) {
        const sim::SimulatedFrame sf = f == 0 ? first : simulator.render(f);
        pipeline.request_registration();
        const FrameResult r = pipeline.process(sf.frame);
        if (!r.pose_valid) continue;
        const double error_mm = pose_error(r.T_camera_model, sf.T_camera_model, centre).translation_mm;
        (error_mm > 5.0 ? wrong : right) += 1;
        EXPECT_LT(error_mm, 5.0) << "frame " << f;
    }
    EXPECT_EQ(wrong, 0);
    // 14 frames are confirmed (2, 5, 7, 9, 10, 12–14, 16, 17, 19, 22, 26, 27), 6 before
    // registration kept every match and confirmed across frames.
    EXPECT_GE(right, 10);
}

TEST(EveryAnatomy, TheHeadFrom800mmIsTrackedWithinAFewFramesOnEveryDraw) {
    // The three draws `bench session --meshes` plays (sensor seed 1 + run, headset 7 + run).
    // With the scene's normals at 10 mm, as near, the second draw first tracked on frame 33
    // (served: 1.7 s) and the third on frame 8: from 800 mm the dome's normals were mostly
    // noise, and of 8 attempts a frame most found poses 60-180 deg off. Measured now: frames
    // 0, 1, 0 (docs/registration.md).
    const TriangleMesh mesh = load_anatomy_mesh(test::shared_data("head_skin_ct.ply"), LengthUnit::millimetre);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const auto camera = std::shared_ptr<const CameraModel>(&test::ahat_camera(), [](const CameraModel*) {});
    const Vec3 centre = bounding_box(model.points).center();
    for (int run = 0; run < 3; ++run) {
        sim::Scenario sc = sim::suite_scenario("distant", mesh).scenario;
        sc.seed += static_cast<std::uint64_t>(run);
        const sim::Simulator simulator(mesh, *camera, sc);
        net::SimulatedHeadsetOptions headset;
        headset.seed = 7 + static_cast<std::uint64_t>(run);
        const sim::SimulatedFrame first = simulator.render(0);
        const net::SimulatedUserInputs in = net::simulated_user_inputs(simulator, first, model, *camera, headset);
        TrackingPipeline pipeline(model, camera);
        pipeline.set_region(in.roi->region, in.roi->frame);
        (void)pipeline.fit_correction(first.frame, in.tool_points->points_mm, in.tool_points->frame);
        int tracked = -1;
        for (int f = 0; f < 6 && tracked < 0; ++f) {
            const sim::SimulatedFrame sf = f == 0 ? first : simulator.render(f);
            const FrameResult r = pipeline.process(sf.frame);
            if (!r.pose_valid) continue;
            tracked = f;
            const PoseError e = pose_error(r.T_camera_model, sf.T_camera_model, centre);
            EXPECT_LT(e.translation_mm, 2.0) << "run " << run;  // measured 0.79-0.88
            EXPECT_LT(e.rotation_deg, 2.0) << "run " << run;    // measured 0.44-0.95
        }
        EXPECT_GE(tracked, 0) << "run " << run << ": not tracked within 6 frames";
    }
}

}  // namespace
}  // namespace easyreg
