#pragma once
// The paper's stage experiment ("Comparison with industrial solutions", Fig. stage) as a
// scripted simulation: a 3D-printed anatomy on a translation stage / rotation platform, moved
// between positions and held still at each while poses are recorded. The plan says which
// frames are held where, so a bench can pair poses of adjacent positions.
#include <string>
#include <vector>

#include "easyreg/sim/scenario.hpp"

namespace easyreg::sim {

struct StageCondition {
    std::string name;          ///< e.g. "x10", "z50", "rot30"
    bool rotation = false;     ///< about the world's vertical through the anatomy's centre
    double amount = 0.0;       ///< mm, or degrees for a rotation
    int back_and_forth = 1;    ///< moves there and back this many times (2 moves each)
    bool in_paper = true;      ///< the paper measured it (else one of our additions)
};

/// The paper's conditions (10 mm along x, 20 back-and-forth; 50 mm along x; 50 mm along z,
/// the depth; 15 and 30 deg about the vertical), then the rotations it did not try (60, 90,
/// 180 deg). `back_and_forth` for the others: 3.
[[nodiscard]] std::vector<StageCondition> stage_conditions(int x10_back_and_forth = 20, int others_back_and_forth = 3);

struct StageTiming {
    int poses_per_position = 50;     ///< the paper's 50 poses at each position
    double settle_s = 0.2;           ///< held before recording starts
    double speed_mm_s = 20.0;        ///< stage translation speed
    double angular_speed_deg_s = 30.0;
};

struct StageHold {
    int position = 0;        ///< 0, 1, 2, … in the order visited
    int first_frame = 0;     ///< recorded frames: [first_frame, first_frame + frames)
    int frames = 0;
    Vec3 offset_mm = Vec3::Zero();     ///< the stage's displacement from its start (world)
    double rotation_deg = 0.0;         ///< about the vertical
};

struct StagePlan {
    StageCondition condition;
    Scenario scenario;
    std::vector<StageHold> holds;
    Vec3 depth_axis_world = Vec3::UnitZ();  ///< "z": towards the camera along its optical axis
};

/// A static camera (the operator's head nearly still: 1 mm, 0.1 deg of sway) 500 mm from the
/// anatomy (PLA, as printed), 30 deg above the stage. "x" is the camera's image x direction
/// (lateral), "z" the camera's optical axis (depth).
[[nodiscard]] StagePlan make_stage_plan(const TriangleMesh& mesh, const StageCondition& condition,
                                        const StageTiming& timing = {});

}  // namespace easyreg::sim
