#pragma once
// What the tracker says about each frame: its state and, when it has no pose, why.
#include <cstdint>

namespace easyreg {

/// SEARCHING: not registered yet (or after a reset). TRACKING: this frame's pose passed the
/// quality gate. LOST: the anatomy was found before and this frame failed; its pose must not
/// be shown, and the server re-registers until it is found again.
enum class TrackingState : std::uint8_t { searching = 0, tracking = 1, lost = 2 };

/// Why a frame has no pose (or `none`).
enum class PoseReason : std::uint8_t {
    none = 0,
    registering = 1,          ///< global registration is running on an earlier frame
    registration_failed = 2,  ///< global registration found no valid pose in this frame
    too_few_points = 3,       ///< the region (or the predicted model box) holds too few points
    high_rmse = 4,            ///< the ICP fit's RMSE is above the gate's limit
    pose_jump = 5,            ///< the ICP pose moved implausibly far from the last one
    paused = 6,               ///< tracking paused by a command
    no_camera = 7,            ///< the frame does not match the camera model
    few_inliers = 8,          ///< too small a share of the box's points lands on the model
    ill_conditioned = 9,      ///< the visible surface lets the pose slide (flat or round)
    low_support = 10,         ///< far fewer model-supporting points than at registration (occluded)
};

[[nodiscard]] const char* state_name(TrackingState state);
[[nodiscard]] const char* reason_name(PoseReason reason);

}  // namespace easyreg
