#include "easyreg/sim/stage_plan.hpp"

#include <cmath>

namespace easyreg::sim {

std::vector<StageCondition> stage_conditions(int x10_back_and_forth, int others) {
    return {
        {"x10", false, 10.0, x10_back_and_forth, true}, {"x50", false, 50.0, others, true},
        {"z50", false, 50.0, others, true},             {"rot15", true, 15.0, others, true},
        {"rot30", true, 30.0, others, true},            {"rot60", true, 60.0, others, false},
        {"rot90", true, 90.0, others, false},           {"rot180", true, 180.0, others, false},
    };
}

StagePlan make_stage_plan(const TriangleMesh& mesh, const StageCondition& c, const StageTiming& timing) {
    Placement p;
    p.view_elevation_deg = 30.0;
    StagePlan plan;
    plan.condition = c;
    plan.scenario = make_scenario(mesh, p);
    Scenario& s = plan.scenario;
    s.anatomy_material = "pla";
    s.head_motion.sway_amplitude_mm = Vec3(1.0, 0.5, 0.5);
    s.head_motion.rotation_jitter_deg = Vec3(0.1, 0.1, 0.05);
    const Pose T_wc = s.T_world_camera(0.0);
    const Vec3 lateral = T_wc.linear().col(0);
    plan.depth_axis_world = -T_wc.linear().col(2);  // from the anatomy towards the camera
    const Vec3 direction = c.name.front() == 'z' ? plan.depth_axis_world : lateral;

    const double hold_s = timing.settle_s + timing.poses_per_position / s.fps;
    const double move_s = c.rotation ? c.amount / timing.angular_speed_deg_s : c.amount / timing.speed_mm_s;
    double t = 0.0;
    const int positions = 2 * c.back_and_forth + 1;
    for (int k = 0; k < positions; ++k) {
        const bool there = k % 2 == 1;
        Waypoint arrive, leave;
        arrive.t_s = t;
        if (c.rotation)
            arrive.rotation_deg = Vec3(0, 0, there ? c.amount : 0.0);
        else
            arrive.offset_mm = there ? Vec3(c.amount * direction) : Vec3::Zero();
        leave = arrive;
        leave.t_s = t + hold_s;
        s.anatomy_motion.path.push_back(arrive);
        s.anatomy_motion.path.push_back(leave);
        StageHold h;
        h.position = k;
        h.first_frame = static_cast<int>(std::ceil((t + timing.settle_s) * s.fps));
        h.frames = timing.poses_per_position;
        h.offset_mm = arrive.offset_mm;
        h.rotation_deg = arrive.rotation_deg.z();
        plan.holds.push_back(h);
        t += hold_s + move_s;
    }
    s.frames = plan.holds.back().first_frame + plan.holds.back().frames;
    return plan;
}

}  // namespace easyreg::sim
