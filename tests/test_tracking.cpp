// The tracking pipeline's state machine, driven frame by frame with simulated AHAT frames (no
// sockets, no real-time pacing): the first frame registers onto the truth; each quality-gate
// reason is produced on purpose and reported as LOST without a pose; failures re-register
// only after lost_after_failures frames and only when the local retry fails; pause,
// register-now, reset and frames the camera does not fit.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/sim/scenario.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/sim/simulator.hpp"
#include "easyreg/tracking/pipeline.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

constexpr double kMaxErrorMm = 1.5, kMaxErrorDeg = 1.0;
constexpr std::int64_t kFramePeriodTicks = 222222;  // 45 Hz

struct SharedData {
    TriangleMesh mesh;
    PointCloud model;
    Vec3 centre;  ///< model frame: where pose errors are measured
    std::shared_ptr<const CameraModel> camera;
    sim::Scenario scene;
    std::vector<sim::SimulatedFrame> frames;  ///< the default static scene, frames 0..5
};

/// The default demo scene without the skin's 6 mm range bias: removing that is the depth
/// correction's job (test_depth_correction.cpp); without it the pose can be held to the truth.
sim::Scenario default_scene(const TriangleMesh& mesh) {
    sim::Scenario sc = sim::make_scenario(mesh);
    sc.sensor.material_bias = false;
    return sc;
}

const SharedData& shared() {
    static const SharedData d = [] {
        SharedData s;
        s.mesh = read_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
        orient_outward(s.mesh);
        s.model = prepare_model_from_mesh(s.mesh).cloud;
        s.centre = bounding_box(s.model.points).center();
        s.camera = load_camera(test::bundled_data("ahat/ahat_lut_sttar.npy"));
        s.scene = default_scene(s.mesh);
        const sim::Simulator simulator(s.mesh, *s.camera, s.scene);
        for (int k = 0; k < 6; ++k) s.frames.push_back(simulator.render(k));
        return s;
    }();
    return d;
}

/// Default parameters, built once (about a second); every test starts from fresh().
TrackingPipeline& fresh() {
    static TrackingPipeline p(shared().model, shared().camera);
    p.reset();
    return p;
}

sim::SimulatedFrame render(const sim::Scenario& sc, int index, const TriangleMesh& mesh = shared().mesh) {
    return sim::Simulator(mesh, *shared().camera, sc).render(index);
}

/// The anatomy's centre in the world at t = 0 (occluders are placed relative to it).
Vec3 anatomy_centre_world() { return shared().scene.T_world_model(0.0) * shared().centre; }

sim::Scenario with_occluder(Vec3 centre, Vec3 radii, const std::string& material) {
    sim::Scenario sc = shared().scene;
    sim::Occluder o;
    o.center_mm = centre;
    o.radii_mm = radii;
    o.material = material;
    sc.occluders.push_back(o);
    return sc;
}

sim::Scenario anatomy_moved(const Vec3& offset_world_mm) {
    sim::Scenario sc = shared().scene;
    sc.T_world_model_base.translation() += offset_world_mm;
    return sc;
}

/// What the headset sends with its lens covered: no valid pixel, `periods` frames after `after`.
Frame covered_lens(const Frame& after, int periods) {
    Frame f = Frame::blank();
    f.host_ticks = after.host_ticks + periods * kFramePeriodTicks;
    f.sequence = after.sequence + static_cast<std::uint64_t>(periods);
    return f;
}

void expect_on_truth(const FrameResult& r, const sim::SimulatedFrame& f, const Vec3& centre = shared().centre) {
    ASSERT_TRUE(r.pose_valid) << reason_name(r.reason);
    EXPECT_EQ(r.state, TrackingState::tracking) << state_name(r.state);
    EXPECT_EQ(r.reason, PoseReason::none) << reason_name(r.reason);
    const PoseError e = pose_error(r.T_camera_model, f.T_camera_model, centre);
    EXPECT_LT(e.translation_mm, kMaxErrorMm);
    EXPECT_LT(e.rotation_deg, kMaxErrorDeg);
}

/// A failed frame after tracking: LOST at once, and no pose leaves the pipeline.
void expect_lost(const FrameResult& r, PoseReason why) {
    EXPECT_EQ(r.reason, why) << "got " << reason_name(r.reason);
    EXPECT_FALSE(r.pose_valid);
    EXPECT_EQ(r.state, TrackingState::lost) << state_name(r.state);
    EXPECT_TRUE(r.T_camera_model.isApprox(Pose::Identity()));
}

/// Registers on `f` and checks it worked, so a later expectation is about the later frame.
FrameResult start_tracking(TrackingPipeline& p, const sim::SimulatedFrame& f,
                           const Vec3& centre = shared().centre) {
    const FrameResult r = p.process(f.frame);
    EXPECT_TRUE(r.registered);
    expect_on_truth(r, f, centre);
    return r;
}

TEST(Tracking, FirstFrameRegistersOntoTheTruthAndTheNextIsTracked) {
    TrackingPipeline& p = fresh();
    EXPECT_EQ(p.state(), TrackingState::searching);
    const auto before = p.counters();
    start_tracking(p, shared().frames[0]);  // measured 0.24 mm / 0.09 deg
    const FrameResult next = p.process(shared().frames[1].frame);
    EXPECT_FALSE(next.registered);  // tracked by ICP, not registered again
    expect_on_truth(next, shared().frames[1]);
    EXPECT_EQ(p.counters().registrations, before.registrations + 1);
    EXPECT_EQ(p.counters().registrations_failed, before.registrations_failed);
    EXPECT_EQ(p.counters().tracked, before.tracked + 2);
}

TEST(Tracking, ASmallViewIsTrackedOnEveryPixelForTheWholeTrack) {
    // fine_tracking_window_px: a model box spanning fewer pixels where it registered reads
    // every pixel (a vertebra, any anatomy from 800 mm), for the whole track.
    const auto tracked_points = [](int fine_below_px) {
        PipelineParams pp;
        pp.fine_tracking_window_px = fine_below_px;
        TrackingPipeline p(shared().model, shared().camera, pp);
        start_tracking(p, shared().frames[0]);
        std::vector<std::size_t> points;
        for (int k = 1; k < 6; ++k) {
            const FrameResult r = p.process(shared().frames[k].frame);
            expect_on_truth(r, shared().frames[k]);
            points.push_back(r.scene_points);
        }
        return points;
    };
    const auto coarse = tracked_points(0), fine = tracked_points(1000000);
    for (std::size_t k = 0; k < coarse.size(); ++k) {
        EXPECT_GT(fine[k], 3 * coarse[k]) << "frame " << k + 1;
        EXPECT_LT(fine[k], 5 * coarse[k]) << "frame " << k + 1;
    }
}

TEST(Tracking, APoseOneFramesAttemptFoundIsConfirmedByTheNextFramesAttempt) {
    // registration_memory_s: a pose that validated on a registration frame stands on the next
    // one (in the world frame), so with one attempt per frame, which alone never confirms,
    // the second frame confirms it; without the memory, or with it shorter than a frame
    // period, no frame does.
    const auto first_tracked = [](double memory_s) {
        PipelineParams pp;
        pp.global.max_attempts = 1;
        pp.registration_memory_s = memory_s;
        TrackingPipeline p(shared().model, shared().camera, pp);
        for (int k = 0; k < 6; ++k) {
            const FrameResult r = p.process(shared().frames[k].frame);
            EXPECT_TRUE(r.registered) << "frame " << k;
            if (r.pose_valid) {
                expect_on_truth(r, shared().frames[k]);
                return k;
            }
            EXPECT_EQ(r.reason, PoseReason::registration_failed) << reason_name(r.reason);
        }
        return -1;
    };
    EXPECT_EQ(first_tracked(1.0), 1);
    EXPECT_EQ(first_tracked(0.0), -1);
    EXPECT_EQ(first_tracked(0.01), -1);  // frames are 22 ms apart
}

// --- The quality gate: every reason, each produced on purpose. ---

/// Between a noise-free frame's RMSE (0.39 mm) and a default one's (0.82 mm). The default
/// 2.5 mm cannot be reached in practice: the RMSE is taken over inliers within 3 mm.
TrackingPipeline& strict_rmse_pipeline() {
    static TrackingPipeline p = [] {
        PipelineParams pp;
        pp.gate.max_rmse_mm = 0.7;
        return TrackingPipeline(shared().model, shared().camera, pp);
    }();
    p.reset();
    return p;
}

TEST(Tracking, StrictRmseGateFailsTheRegistrationItselfAndKeepsSearching) {
    TrackingPipeline& p = strict_rmse_pipeline();
    const auto before = p.counters();
    const FrameResult r = p.process(shared().frames[0].frame);
    EXPECT_TRUE(r.registered);
    EXPECT_EQ(r.reason, PoseReason::high_rmse) << reason_name(r.reason);
    EXPECT_GT(r.rmse_mm, 0.7);  // measured 0.82
    EXPECT_FALSE(r.pose_valid);
    EXPECT_EQ(r.state, TrackingState::searching);  // never found: not LOST
    EXPECT_EQ(p.counters().registrations_failed, before.registrations_failed + 1);
}

TEST(Tracking, NoisyFrameFailsTheRmseGateAndIsLost) {
    TrackingPipeline& p = strict_rmse_pipeline();
    sim::Scenario clean = shared().scene, noisy = shared().scene;
    clean.sensor.depth_noise = false;
    noisy.sensor.sigma_ref_mm = 3.0;  // three times the default at every brightness
    noisy.sensor.sigma_min_mm = 2.0;
    start_tracking(p, render(clean, 0));
    const FrameResult r = p.process(render(noisy, 1).frame);
    expect_lost(r, PoseReason::high_rmse);
    EXPECT_GT(r.rmse_mm, 0.7);  // measured 1.37
}

TEST(Tracking, HandOnTheAnatomyFailsTheInlierGate) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    // A gloved hand lying on the anatomy, inside the model box: its points land on no model.
    const Vec3 on_top = anatomy_centre_world() + Vec3(0, 0, 30);
    const FrameResult r = p.process(render(with_occluder(on_top, {100, 60, 20}, "glove"), 1).frame);
    expect_lost(r, PoseReason::few_inliers);
    EXPECT_LT(r.inlier_fraction, 0.3);  // measured 0.08 of 1504 box points
    EXPECT_GE(r.scene_points, 150u);
    expect_on_truth(p.process(shared().frames[2].frame), shared().frames[2]);  // hand gone
}

/// The spine with a 160 x 80 mm plate 20 mm above the table in front of it, as one model: the
/// whole is well conditioned, the plate alone lets the pose slide in its plane. (A larger plate
/// fails the registration's own conditioning test; one on the table is removed with it.)
TriangleMesh anatomy_with_plate() {
    const Pose T_model_world = shared().scene.T_world_model_base.inverse();
    TriangleMesh plate = test::square_mesh(40.0);
    for (auto& v : plate.vertices) v = T_model_world * Vec3(2.0 * v.x(), v.y() - 110.0, 20.0);
    TriangleMesh m = shared().mesh;
    const int first = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), plate.vertices.begin(), plate.vertices.end());
    for (const auto& f : plate.faces) m.faces.push_back(f + Eigen::Vector3i::Constant(first));
    orient_outward(m);
    return m;
}

TEST(Tracking, OnlyAFlatPartInViewIsIllConditioned) {
    const TriangleMesh mesh = anatomy_with_plate();
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const Vec3 centre = bounding_box(model.points).center();
    TrackingPipeline p(model, shared().camera);
    start_tracking(p, render(shared().scene, 0, mesh), centre);  // measured 0.13 mm / 0.04 deg
    // A drape held just above the model box hides the spine from the camera, not the plate.
    const Vec3 c = anatomy_centre_world();
    const sim::Scenario hidden = with_occluder({c.x(), c.y() - 29.0, 112.0}, {150, 105, 5}, "drape");
    const FrameResult r = p.process(render(hidden, 1, mesh).frame);
    expect_lost(r, PoseReason::ill_conditioned);
    EXPECT_GE(r.inlier_fraction, 0.3);  // measured 0.60: it is not a poor fit
    EXPECT_GE(r.scene_points, 150u);    // measured 793
}

TEST(Tracking, DrapeOverMostOfTheAnatomyIsLowSupport) {
    TrackingPipeline& p = fresh();
    const FrameResult reg = start_tracking(p, shared().frames[0]);
    // High above the box (outside it): what is left still fits, but far less of it.
    const Vec3 above = anatomy_centre_world() + Vec3(0, -60, 110);
    const FrameResult r = p.process(render(with_occluder(above, {60, 120, 15}, "drape"), 1).frame);
    expect_lost(r, PoseReason::low_support);
    EXPECT_GE(r.inlier_fraction, 0.3);  // measured 0.39
    EXPECT_GE(r.scene_points, 150u);    // measured 188
    const double support = r.inlier_fraction * static_cast<double>(r.scene_points);
    const double at_registration = reg.inlier_fraction * static_cast<double>(reg.scene_points);
    EXPECT_LT(support, 0.3 * at_registration);  // measured 73 against 0.3 x 680
}

TEST(Tracking, StepNoAnatomyCanMakeInOneTickIsPoseJumpButIsTrackedOverASecond) {
    TrackingPipeline& p = fresh();
    const FrameResult reg = start_tracking(p, shared().frames[0]);
    sim::SimulatedFrame jumped = render(anatomy_moved({0, 6, 0}), 1);
    jumped.frame.host_ticks = reg.host_ticks + 1;  // 6 mm in 100 ns: allowed is 3 mm + 400 mm/s x dt
    expect_lost(p.process(jumped.frame), PoseReason::pose_jump);
    jumped.frame.host_ticks = reg.host_ticks + 10'000'000;  // the same 6 mm over 1 s is plausible
    expect_on_truth(p.process(jumped.frame), jumped);
}

// --- LOST, the local retry and re-registration. ---

TEST(Tracking, FailuresAreLostAtOnceAndReRegisterOnlyAfterLostAfterFailures) {
    TrackingPipeline& p = fresh();
    const Frame& f0 = shared().frames[0].frame;
    start_tracking(p, shared().frames[0]);
    const auto before = p.counters();
    for (int k = 1; k <= 2; ++k) {
        const FrameResult r = p.process(covered_lens(f0, k));
        expect_lost(r, PoseReason::too_few_points);
        EXPECT_FALSE(r.registered);
    }
    // Moved 80 mm while unseen for 0.6 s (a registration that says it moved 80 mm in the 67 ms
    // of frames 0-3 is refused: faster than the gate's 400 mm/s): the local track cannot
    // follow, and the third failure still does not register.
    const sim::Scenario moved = anatomy_moved({80, 0, 0});
    const FrameResult third = p.process(render(moved, 27).frame);
    EXPECT_FALSE(third.pose_valid);
    EXPECT_EQ(third.state, TrackingState::lost);
    EXPECT_FALSE(third.registered);
    EXPECT_EQ(p.counters().registrations, before.registrations);
    const sim::SimulatedFrame fourth = render(moved, 28);
    const FrameResult r = p.process(fourth.frame);
    EXPECT_TRUE(r.registered);
    expect_on_truth(r, fourth);  // measured 0.13 mm / 0.09 deg
    EXPECT_EQ(p.counters().registrations, before.registrations + 1);
    EXPECT_EQ(p.counters().recoveries, before.recoveries + 1);
}

// A registration is held to the gate's speed and rotation rate from where the anatomy was last
// accepted: a symmetric surface has let two attempts agree on a flip 180 deg from a head tracked
// 0.2 s before (tests/test_every_anatomy.cpp). Here a true 80 mm move, seen 67 ms and 0.6 s on.
TEST(Tracking, ARegistrationTheAnatomyCouldNotHaveReachedSinceLastSeenIsRefused) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    const sim::Scenario moved = anatomy_moved({80, 0, 0});
    p.request_registration();
    const FrameResult too_soon = p.process(render(moved, 3).frame);
    EXPECT_TRUE(too_soon.registered);
    EXPECT_FALSE(too_soon.pose_valid);
    EXPECT_EQ(too_soon.reason, PoseReason::pose_jump);
    p.request_registration();
    const sim::SimulatedFrame later = render(moved, 27);
    const FrameResult r = p.process(later.frame);
    EXPECT_TRUE(r.registered);
    expect_on_truth(r, later);
}

TEST(Tracking, BriefOcclusionIsRecoveredByTheLocalRetryWithoutRegistering) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    const int due = PipelineParams{}.lost_after_failures;
    for (int k = 1; k <= due; ++k)
        expect_lost(p.process(covered_lens(shared().frames[0].frame, k)), PoseReason::too_few_points);
    const auto before = p.counters();
    // Re-registration is due on this frame, but the track from the last success is tried first.
    const sim::SimulatedFrame& back = shared().frames[static_cast<std::size_t>(due + 1)];
    const FrameResult r = p.process(back.frame);
    EXPECT_FALSE(r.registered);
    expect_on_truth(r, back);
    EXPECT_EQ(p.counters().registrations, before.registrations);
    EXPECT_EQ(p.counters().recoveries, before.recoveries + 1);
}

// The anatomy moved 40 mm while hidden for 1 s. The local retry from the last success used to
// lock on 38 mm / 6.7 deg off (RMSE 1.2 mm, inlier fraction 0.31, both inside the gate, and a
// pose_jump allowance of 403 mm after 1 s) and report TRACKING. A re-acquisition may now only
// find the anatomy where it was hidden; anywhere else is global registration's job.
TEST(Tracking, AnatomyMovedWhileHiddenIsNeverTrackedWrongly) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    for (int k = 1; k <= 3; ++k) (void)p.process(covered_lens(shared().frames[0].frame, k));
    const sim::SimulatedFrame back = render(anatomy_moved({40, 0, 0}), 45);
    const FrameResult r = p.process(back.frame);
    EXPECT_TRUE(r.registered) << "the retry's far-off fit must be left to registration";
    ASSERT_TRUE(r.pose_valid);
    expect_on_truth(r, back);
}

// --- Commands and frames the camera does not fit. ---

TEST(Tracking, PausedFramesHaveNoPoseAndTrackingResumesWithoutRegistering) {
    TrackingPipeline& p = fresh();
    p.set_paused(true);  // while searching: nothing registers
    const FrameResult idle = p.process(shared().frames[0].frame);
    EXPECT_EQ(idle.reason, PoseReason::paused);
    EXPECT_EQ(idle.state, TrackingState::searching);
    EXPECT_FALSE(idle.registered);
    p.set_paused(false);
    start_tracking(p, shared().frames[0]);
    const auto before = p.counters();
    p.set_paused(true);
    expect_lost(p.process(shared().frames[1].frame), PoseReason::paused);  // never TRACKING without a pose
    p.set_paused(false);
    const FrameResult r = p.process(shared().frames[2].frame);
    EXPECT_FALSE(r.registered);
    expect_on_truth(r, shared().frames[2]);
    EXPECT_EQ(p.counters().registrations, before.registrations);
}

TEST(Tracking, RegisterNowRegistersTheNextFrameWhileTracking) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    EXPECT_FALSE(p.process(shared().frames[1].frame).registered);
    p.request_registration();
    const FrameResult r = p.process(shared().frames[2].frame);
    EXPECT_TRUE(r.registered);
    expect_on_truth(r, shared().frames[2]);
    EXPECT_FALSE(p.process(shared().frames[3].frame).registered);  // once, not from now on
}

TEST(Tracking, ResetGoesBackToSearchingUnpausedAndRegistersAgain) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    EXPECT_FALSE(p.process(shared().frames[1].frame).registered);
    p.set_paused(true);
    p.reset();
    EXPECT_EQ(p.state(), TrackingState::searching);
    const FrameResult r = p.process(shared().frames[2].frame);
    EXPECT_TRUE(r.registered);
    expect_on_truth(r, shared().frames[2]);
}

/// Another sensor mode's size, and a frame whose header says 512 x 512 but whose data is short.
std::vector<Frame> frames_the_camera_does_not_fit() {
    Frame truncated = shared().frames[1].frame;
    truncated.depth_mm.resize(truncated.depth_mm.size() / 2);
    return {Frame::blank(320, 288), truncated};
}

TEST(Tracking, FrameTheCameraDoesNotFitIsNoCameraAndNoFailure) {
    TrackingPipeline& p = fresh();
    const auto before = p.counters();
    const FrameResult searching = p.process(Frame::blank(320, 288));
    EXPECT_EQ(searching.reason, PoseReason::no_camera);
    EXPECT_EQ(searching.state, TrackingState::searching);
    EXPECT_FALSE(searching.registered);
    EXPECT_EQ(p.counters().frames, before.frames + 1);
    start_tracking(p, shared().frames[0]);
    for (const Frame& f : frames_the_camera_does_not_fit()) {
        const FrameResult r = p.process(f);
        EXPECT_EQ(r.reason, PoseReason::no_camera);
        EXPECT_FALSE(r.pose_valid);
    }
    // Not counted as tracking failures: the next good frame is tracked, not registered.
    const FrameResult r = p.process(shared().frames[2].frame);
    EXPECT_FALSE(r.registered);
    expect_on_truth(r, shared().frames[2]);
    EXPECT_EQ(p.counters().registrations, before.registrations + 1);
}

// Fails today: process() returns early for no_camera with the internal state, so a frame the
// camera does not fit while tracking is reported TRACKING without a pose.
TEST(Tracking, FrameTheCameraDoesNotFitWhileTrackingIsNotReportedTracking) {
    TrackingPipeline& p = fresh();
    start_tracking(p, shared().frames[0]);
    for (const Frame& f : frames_the_camera_does_not_fit()) expect_lost(p.process(f), PoseReason::no_camera);
}

/// Model points facing the camera at `f`, in its camera frame: what a tracked tool traces.
std::vector<Vec3> traced_points(const sim::SimulatedFrame& f, int count) {
    const PointCloud& m = shared().model;
    std::vector<Vec3> facing;
    for (std::size_t i = 0; i < m.size(); ++i) {
        const Vec3 q = f.T_camera_model * m.points[i];
        if ((f.T_camera_model.linear() * m.normals[i]).dot(-q.normalized()) > 0.5) facing.push_back(q);
    }
    std::vector<Vec3> picked;
    for (std::size_t k = 0; k < static_cast<std::size_t>(count); ++k) picked.push_back(facing[k * facing.size() / count]);
    return picked;
}

// The correction's region is the sphere around the traced points (+20 mm) where they were
// traced. Left there, an anatomy sliding out of it was corrected on one side only: on the
// realistic sensor a moving tibia was tracked up to 10 degrees off about its axis (and a
// vertebra past 5 mm) with the gate passing. Here skin reads 6 mm far (the classic sensor,
// whose bias the correction removes whole) and the spine slides 90 mm along its length.
TEST(Tracking, TheDepthCorrectionTravelsWithTheAnatomy) {
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.sensor = sim::sensor_preset("classic");
    sc.anatomy_motion.path = {{0.0, Vec3::Zero(), Vec3::Zero()}, {0.2, Vec3::Zero(), Vec3::Zero()},
                              {2.2, Vec3(90, 0, 0), Vec3::Zero()}};
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    TrackingPipeline& p = fresh();
    const sim::SimulatedFrame first = simulator.render(0);
    (void)p.fit_correction(first.frame, traced_points(first, 100), RegionFrame::camera);
    const auto centre_at = [&](const Pose& T_camera_model) {
        return std::get<SphereRegion>(p.correction_at(T_camera_model)->region).center_mm;
    };
    start_tracking(p, first);
    const Vec3 traced_centre_model = first.T_camera_model.inverse() * centre_at(first.T_camera_model);
    double worst_mm = 0, worst_deg = 0;
    for (int k = 1; k < 2.4 * sc.fps; ++k) {
        const sim::SimulatedFrame f = simulator.render(k);
        const FrameResult r = p.process(f.frame);
        ASSERT_TRUE(r.pose_valid) << "frame " << k << ": " << reason_name(r.reason);
        const PoseError e = pose_error(r.T_camera_model, f.T_camera_model, shared().centre);
        worst_mm = std::max(worst_mm, e.translation_mm);
        worst_deg = std::max(worst_deg, e.rotation_deg);
        // The region stays on the same part of the anatomy.
        EXPECT_LT((r.T_camera_model.inverse() * centre_at(r.T_camera_model) - traced_centre_model).norm(), 1e-6);
    }
    // Measured: 0.34 mm / 0.86 deg at worst; left where it was fitted, 2.3 mm / 2.6 deg.
    EXPECT_LT(worst_mm, 1.0);
    EXPECT_LT(worst_deg, 1.2);
    p.set_correction(std::nullopt);
}

}  // namespace
}  // namespace easyreg
