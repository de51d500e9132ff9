// Global registration end to end on the shared CT/MRI-derived meshes: model from prepare,
// scene from the AHAT simulator (real unit-ray table, noise, bias after depth correction,
// table plane, partial view at 300-700 mm), no initial guess.
#include <gtest/gtest.h>

#include <cmath>

#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/global_registration.hpp"
#include "easyreg/bench/registration_trial.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

struct MeshCase {
    const char* file;
    int must_succeed;  // of the 3 trials below; any failure must be flagged, never wrong
};

class GlobalRegistrationOnAnatomy : public ::testing::TestWithParam<MeshCase> {};

TEST_P(GlobalRegistrationOnAnatomy, FindsTheAnatomyOrSaysItDidNot) {
    const MeshCase mc = GetParam();
    TriangleMesh mesh = read_mesh(test::shared_data(mc.file));
    orient_outward(mesh);
    const GlobalRegistration reg(prepare_model_from_mesh(mesh).cloud);
    // On the table: any yaw, tilted up to 30 degrees, at three distances.
    const bench::TrialSpec specs[] = {
        {Vec3(20, -10, 150), 320.0, 55.0, -80.0, 11},
        {Vec3(-25, 15, -60), 520.0, 65.0, -100.0, 12},
        {Vec3(5, 28, 95), 680.0, 60.0, -90.0, 13},
    };
    int succeeded = 0;
    std::string refusals;
    for (bench::TrialSpec spec : specs) {
        // The classic sensor model: on the realistic one fewer trials succeed (docs/benchmarks.md,
        // bench global), none wrongly.
        spec.sensor = sim::sensor_preset("classic");
        const bench::Trial trial = bench::make_trial(mesh, test::ahat_camera(), spec);
        const GlobalResult r = reg.register_scene(trial.scene_camera);
        const auto e = pose_error(r.T_camera_model, trial.T_camera_model_truth, trial.model_centre);
        const bool right = e.rotation_deg < 5.0 && e.translation_mm < 5.0;
        if (r.valid) {
            EXPECT_TRUE(right) << mc.file << " at " << spec.distance_mm << " mm: a wrong pose reported valid ("
                               << e.rotation_deg << " deg, " << e.translation_mm << " mm)";
            succeeded += right;
        } else {
            EXPECT_FALSE(r.reason.empty());
            refusals += "\n  at " + std::to_string(spec.distance_mm) + " mm: " + r.reason + " (error " +
                        std::to_string(e.rotation_deg) + " deg, " + std::to_string(e.translation_mm) + " mm)";
        }
    }
    EXPECT_GE(succeeded, mc.must_succeed) << mc.file << refusals;
}

INSTANTIATE_TEST_SUITE_P(SharedData, GlobalRegistrationOnAnatomy,
                         ::testing::Values(MeshCase{"spine_lumbar_L1-L5_vhm.ply", 3},
                                           MeshCase{"skull_ct.ply", 3}, MeshCase{"face_ct.ply", 3},
                                           MeshCase{"pelvis_sacrum_vhm.ply", 3},
                                           MeshCase{"vertebra_L3_vhm.ply", 3},
                                           MeshCase{"tibia_left_vhf.ply", 3}),
                         [](const auto& info) {
                             std::string n = info.param.file;
                             n = n.substr(0, n.find('.'));
                             for (char& ch : n)
                                 if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });

TEST(GlobalRegistration, EmptyOrFlatScenesAreRefusedWithAReason) {
    TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    const GlobalRegistration reg(prepare_model_from_mesh(mesh).cloud);
    EXPECT_FALSE(reg.register_scene(PointCloud{}).valid);
    PointCloud table;  // a table with nothing on it
    for (int x = -100; x <= 100; x += 2)
        for (int y = -100; y <= 100; y += 2) table.points.emplace_back(x, y, 500.0 + 0.1 * x);
    const GlobalResult r = reg.register_scene(table);
    EXPECT_FALSE(r.valid);
    EXPECT_FALSE(r.reason.empty());
}

// Confirmation across frames: a pose one frame's attempt found stands as an earlier pose on
// the next frame's scene, so one attempt there that finds it again confirms it; a pose that
// does not explain the new scene is dropped, not confirmed.
TEST(GlobalRegistration, AnEarlierFramesPoseIsConfirmedOnlyByAnAttemptThatFindsItAgain) {
    TriangleMesh mesh = read_mesh(test::shared_data("spine_lumbar_L1-L5_vhm.ply"));
    orient_outward(mesh);
    GlobalRegistrationParams one_attempt;
    one_attempt.max_attempts = 1;  // alone, never confirmed
    const GlobalRegistration reg(prepare_model_from_mesh(mesh).cloud, one_attempt);
    bench::TrialSpec spec{Vec3(20, -10, 150), 420.0, 55.0, -80.0, 21};
    spec.sensor = sim::sensor_preset("classic");
    const bench::Trial before = bench::make_trial(mesh, test::ahat_camera(), spec);
    spec.seed = 22;  // the next frame: the same view, a new draw of the sensor's noise
    const bench::Trial now = bench::make_trial(mesh, test::ahat_camera(), spec);
    auto on_truth = [&](const Pose& T) {
        const PoseError e = pose_error(T, now.T_camera_model_truth, now.model_centre);
        return e.rotation_deg < 2.0 && e.translation_mm < 2.0;
    };

    const GlobalResult first = reg.register_scene(before.scene_camera);
    ASSERT_TRUE(first.valid) << first.reason;
    EXPECT_FALSE(first.confirmed);
    ASSERT_EQ(first.valid_poses.size(), 1u);
    EXPECT_EQ(first.valid_poses[0].earlier, -1);

    const GlobalResult again = reg.register_scene(now.scene_camera, {first.T_camera_model});
    EXPECT_TRUE(again.confirmed) << again.reason;
    EXPECT_TRUE(on_truth(again.T_camera_model));
    ASSERT_EQ(again.valid_poses.size(), 1u);
    EXPECT_EQ(again.valid_poses[0].earlier, 0);

    // 40 mm and 30 degrees away: the polish does not bring it onto the scene.
    Pose far = first.T_camera_model;
    far.linear() = Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ()).toRotationMatrix() * far.linear();
    far.translation() += Vec3(40, 0, 0);
    const GlobalResult not_again = reg.register_scene(now.scene_camera, {far});
    EXPECT_FALSE(not_again.confirmed);
    for (const ValidPose& v : not_again.valid_poses) EXPECT_EQ(v.earlier, -1);
}

TEST(GlobalRegistration, TwoEarlierPosesWithinTheAgreementAreTwoFindsOfOnePose) {
    // Two earlier attempts found poses 6 mm apart along the view: more than a polish
    // reproduces (5 mm) but one answer (agreement_mm 10). Unpolished, they stay 6 mm apart.
    TriangleMesh mesh = read_mesh(test::shared_data("spine_lumbar_L1-L5_vhm.ply"));
    orient_outward(mesh);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    bench::TrialSpec spec{Vec3(20, -10, 150), 420.0, 55.0, -80.0, 22};
    spec.sensor = sim::sensor_preset("classic");
    const bench::Trial now = bench::make_trial(mesh, test::ahat_camera(), spec);
    const Pose& truth = now.T_camera_model_truth;
    const Vec3 view = (truth * now.model_centre).normalized();
    Pose nearer = truth, farther = truth;
    nearer.translation() -= 3.0 * view;
    farther.translation() += 3.0 * view;
    GlobalRegistrationParams p;
    p.max_attempts = 1;
    p.refine = false;
    const GlobalResult agreed = GlobalRegistration(model, p).register_scene(now.scene_camera, {nearer, farther});
    EXPECT_TRUE(agreed.confirmed) << agreed.reason;
    EXPECT_EQ(agreed.attempts, 0);  // confirmed before any attempt ran
    ASSERT_EQ(agreed.valid_poses.size(), 1u);
    EXPECT_LT(pose_error(agreed.T_camera_model, truth, now.model_centre).translation_mm, 3.5);

    p.agreement_mm = 5.0;  // the tolerance of "the same pose" before: two poses, no confirmation yet
    const GlobalResult apart = GlobalRegistration(model, p).register_scene(now.scene_camera, {nearer, farther});
    EXPECT_FALSE(apart.confirmed && apart.attempts == 0);
    EXPECT_GE(apart.valid_poses.size(), 2u);
}

TEST(GlobalRegistration, TheScenesNormalRadiusGrowsWithItsRangeNotTheModels) {
    TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    const GlobalRegistration reg(prepare_model_from_mesh(mesh).cloud);
    const auto at_range = [](double range_mm) {
        PointCloud c;
        for (int i = -5; i <= 5; ++i) c.points.push_back(range_mm * Vec3(0.01 * i, 0.0, 1.0).normalized());
        return c;
    };
    const auto& p = reg.params();
    EXPECT_DOUBLE_EQ(reg.scene_normal_radius_mm(at_range(400)), p.scene_features.normal_radius_mm);
    EXPECT_DOUBLE_EQ(reg.scene_normal_radius_mm(at_range(p.near_range_mm)), p.scene_features.normal_radius_mm);
    EXPECT_NEAR(reg.scene_normal_radius_mm(at_range(700)), 12.0, 1e-9);
    EXPECT_NEAR(reg.scene_normal_radius_mm(at_range(800)), p.far_normal_radius_mm, 1e-9);
    EXPECT_NEAR(reg.scene_normal_radius_mm(at_range(1000)), p.far_normal_radius_mm, 1e-9);
    EXPECT_DOUBLE_EQ(p.model_features.normal_radius_mm, 10.0);
}

}  // namespace
}  // namespace easyreg
