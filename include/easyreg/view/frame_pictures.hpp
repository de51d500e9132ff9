#pragma once
// Pictures of one processed frame of the session, for the snapshot files and the web view:
// the pose drawn (this frame's, or the refused candidate in red) and the caption a user reads.
#include <optional>
#include <string>
#include <vector>

#include "easyreg/session/sink.hpp"
#include "easyreg/view/overlay.hpp"

namespace easyreg::view {

[[nodiscard]] SceneView scene_view(const session::SessionFrame& frame);

/// What is drawn for a frame: its pose when it has one, else the candidate the gate refused
/// (flagged, drawn red), else nothing.
struct DrawnPose {
    std::optional<Pose> T_camera_model;
    bool refused = false;
};
[[nodiscard]] DrawnPose drawn_pose(const session::SessionFrame& frame);

/// What every picture of a frame draws: the scene, the style (red for a refusal) and the
/// model's visible points at the drawn pose (none without one).
struct FrameDrawing {
    SceneView view;
    OverlayStyle style;
    std::vector<OverlayPoint> points;
};
[[nodiscard]] FrameDrawing frame_drawing(const session::SessionFrame& frame, const PointCloud& model,
                                         const ResidualColours& colours = {});

/// "TRACKING  RMSE 0.62 mm  inliers 84 %  frame 123" and a second line: the registration's
/// time, or why the pose is not TRACKING.
[[nodiscard]] std::vector<std::string> caption_lines(const session::SessionFrame& frame);

/// The whole snapshot picture (overlay, orthographic views, caption).
[[nodiscard]] RgbImage snapshot_picture(const session::SessionFrame& frame, const PointCloud& model,
                                        const ResidualColours& colours = {});

}  // namespace easyreg::view
