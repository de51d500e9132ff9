#pragma once
// What a frame source hands the session core besides frames: the start of a headset session
// and the user's inputs (region, tool-traced points, commands), whichever source they came
// from (our protocol, hl2ss with a display app, a recording's events file).
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/types.hpp"
#include "easyreg/net/protocol.hpp"

namespace easyreg::session {

using net::Command;
using net::CommandMessage;
using net::RoiMessage;
using net::ToolPointsMessage;

/// A new headset session: the pipeline starts over (the headset's world frame may differ).
struct SessionStart {
    std::shared_ptr<const CameraModel> camera;  ///< the headset's table, or null to keep the server's
    std::optional<Pose> T_rig_camera;
    /// Where the session's camera model came from: "headset" (its HELLO or its own
    /// calibration), "server" (serve --camera, a recording's) or "bundled" (another device's
    /// table shipped with EasyREG), for STATUS.
    std::string camera_source;
    /// Non-empty when the camera may not be this device's: said once, and in every STATUS.
    std::string camera_warning;
};

/// The headset session on `connection` ended (it disconnected or was closed).
struct SessionEnd {};

using SessionEvent = std::variant<SessionStart, RoiMessage, ToolPointsMessage, CommandMessage, SessionEnd>;

[[nodiscard]] const char* command_name(Command command);  ///< "register", "reset", "pause", "resume"

}  // namespace easyreg::session
