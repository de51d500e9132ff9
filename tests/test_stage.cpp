// The stage experiment's pieces: the scripted plan (positions held where the stage put them)
// and the paper's relative error between adjacent positions.
#include <gtest/gtest.h>

#include "easyreg/bench/stage_errors.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/anatomy_io.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/sim/stage_plan.hpp"
#include "easyreg/tracking/pipeline.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

Pose at(const Vec3& offset, double rotation_deg) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(rotation_deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
    T.translation() = offset;
    return T;
}

TEST(Stage, ExactPosesHaveNoRelativeErrorAndAKnownSlipShows) {
    // Three positions, 10 mm apart along x, five poses each.
    const std::vector<Vec3> offsets = {Vec3::Zero(), Vec3(10, 0, 0), Vec3::Zero()};
    const std::vector<double> none = {0, 0, 0};
    std::vector<std::vector<Pose>> poses(3);
    for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 5; ++i) poses[k].push_back(at(offsets[k], 0));
    const Vec3 centre(0, 0, 0);
    auto e = bench::stage_relative_errors(poses, offsets, none, false, centre, 200, 3);
    ASSERT_EQ(e.samples, 200u);
    EXPECT_NEAR(*e.median, 0.0, 1e-12);
    EXPECT_NEAR(*e.vector_median, 0.0, 1e-12);
    // The middle position measured 0.5 mm short along x and 2 mm off sideways: the paper's
    // distance error sees |sqrt(9.5^2 + 2^2) - 10| = 0.29 mm, the vector error 2.06 mm.
    for (auto& T : poses[1]) T.translation() = Vec3(9.5, 2, 0);
    e = bench::stage_relative_errors(poses, offsets, none, false, centre, 200, 3);
    EXPECT_NEAR(*e.median, std::abs(std::hypot(9.5, 2.0) - 10.0), 1e-9);
    EXPECT_NEAR(*e.vector_median, std::hypot(0.5, 2.0), 1e-9);
    // A position without a pose is counted and its pairs are left out.
    poses[2].clear();
    e = bench::stage_relative_errors(poses, offsets, none, false, centre, 50, 3);
    EXPECT_EQ(e.positions_without_pose, 1u);
    EXPECT_EQ(e.samples, 50u);
}

TEST(Stage, RotationErrorsCompareAnglesAboutTheVertical) {
    const std::vector<Vec3> zero(2, Vec3::Zero());
    const std::vector<double> known = {0, 30};
    std::vector<std::vector<Pose>> poses = {{at(Vec3::Zero(), 0)}, {at(Vec3::Zero(), 31)}};
    const auto e = bench::stage_relative_errors(poses, zero, known, true, Vec3::Zero(), 10, 1);
    EXPECT_NEAR(*e.median, 1.0, 1e-9);
    EXPECT_NEAR(*e.vector_median, 1.0, 1e-9);
}

TEST(Stage, ThePlanHoldsEachPositionWhereTheStagePutIt) {
    const TriangleMesh mesh = test::square_mesh(40.0);
    sim::StageTiming timing;
    timing.poses_per_position = 10;
    for (const auto& c : sim::stage_conditions(2, 1)) {
        const sim::StagePlan plan = sim::make_stage_plan(mesh, c, timing);
        ASSERT_EQ(plan.holds.size(), static_cast<std::size_t>(2 * c.back_and_forth + 1)) << c.name;
        EXPECT_EQ(plan.scenario.anatomy_material, "pla");
        const Pose T0 = plan.scenario.T_world_model(0.0);
        for (const auto& h : plan.holds) {
            // Every recorded frame of a hold sees the anatomy at the hold's stage position.
            for (int f : {h.first_frame, h.first_frame + h.frames - 1}) {
                const Pose T = plan.scenario.T_world_model(plan.scenario.time_s(f));
                const Vec3 moved = T.translation() - T0.translation();
                const double turned = Eigen::AngleAxisd(T.linear() * T0.linear().transpose()).angle() * 180 / M_PI;
                if (c.rotation) {
                    EXPECT_NEAR(turned, h.rotation_deg, 1e-6) << c.name << " frame " << f;
                } else {
                    EXPECT_NEAR((moved - h.offset_mm).norm(), 0.0, 1e-6) << c.name << " frame " << f;
                    EXPECT_NEAR(h.offset_mm.norm(), h.position % 2 ? c.amount : 0.0, 1e-9);
                }
            }
            EXPECT_LE(h.first_frame + h.frames, plan.scenario.frames);
        }
        if (c.name == "z50") {
            // Depth: along the camera's optical axis.
            const Vec3 axis = -plan.scenario.T_world_camera(0.0).linear().col(2);
            EXPECT_NEAR(plan.holds[1].offset_mm.normalized().dot(axis), 1.0, 1e-9);
        }
    }
}

TEST(Stage, ThePrintsCorrectionIsAdoptedOnceItsLimitIsRaised) {
    // PLA reads 10-18 mm far on the realistic sensor model (more where it tilts). With the
    // offset limit raised to 20 mm, as docs/cli.md tells a phantom's user, pairing stayed at
    // 15 mm: 44 of the 100 tool points paired and the correction was refused, so the whole
    // stage experiment ran uncorrected (x50's relative error 1.01 mm instead of 0.24 mm).
    const TriangleMesh mesh = load_anatomy_mesh(test::shared_data("spine_lumbar_L1-L5_vhm.ply"), LengthUnit::millimetre);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const auto camera = std::shared_ptr<const CameraModel>(&test::ahat_camera(), [](const CameraModel*) {});
    sim::StagePlan plan = sim::make_stage_plan(mesh, sim::stage_conditions(1, 1).front(), {});
    plan.scenario.sensor = sim::sensor_preset("realistic");
    const sim::Simulator simulator(mesh, *camera, plan.scenario);
    const sim::SimulatedFrame first = simulator.render(0);
    const net::SimulatedUserInputs in = net::simulated_user_inputs(simulator, first, model, *camera, {});
    ASSERT_TRUE(in.tool_points.has_value());

    PipelineParams phantom;
    phantom.correction_limits.max_offset_mm = 20.0;
    TrackingPipeline raised(model, camera, phantom);
    const DepthCorrectionFit fit = raised.fit_correction(first.frame, in.tool_points->points_mm, in.tool_points->frame);
    // 60 pair (44 at 15 mm); half is what the plausibility rule asks. The rest read over 30 mm
    // far or more than 3 mm off the others at their tilt (the print's bias varies across it).
    EXPECT_GE(fit.paired, 55) << "of " << fit.tool_points;
    EXPECT_GT(fit.correction.range_offset_mm, 10.0);  // the print's bias, beyond skin's limit
    EXPECT_GE(fit.reduction, 0.7);
    EXPECT_FALSE(raised.correction_refused().has_value());

    // At the default limit the same print is still refused, saying why.
    TrackingPipeline skin(model, camera);
    EXPECT_THROW((void)skin.fit_correction(first.frame, in.tool_points->points_mm, in.tool_points->frame),
                 std::invalid_argument);
    ASSERT_TRUE(skin.correction_refused().has_value());
    EXPECT_NE(skin.correction_refused()->find("mm"), std::string::npos) << *skin.correction_refused();
}

}  // namespace
}  // namespace easyreg
