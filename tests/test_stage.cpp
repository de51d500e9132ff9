// The stage experiment's pieces: the scripted plan (positions held where the stage put them)
// and the paper's relative error between adjacent positions.
#include <gtest/gtest.h>

#include "easyreg/bench/stage_errors.hpp"
#include "easyreg/sim/stage_plan.hpp"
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

}  // namespace
}  // namespace easyreg
