#pragma once
// A simulated HoloLens 2 over a real socket: renders a scenario, then plays it to a server in
// real time — HELLO (with its unit-ray table and T_rig_camera), the region a user would mark,
// tool-traced surface points for the depth correction, then 45 Hz FRAMEs — and collects every
// POSE for scoring against the simulator's ground truth.
#include <functional>
#include <string>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/net/protocol.hpp"
#include "easyreg/session/report.hpp"
#include "easyreg/sim/simulator.hpp"

namespace easyreg::net {

using session::FrameOutcome;
using session::ReportContext;

struct SimulatedHeadsetOptions {
    std::string host = "127.0.0.1";
    int port = 9100;
    std::string token;
    std::string device = "simulated HoloLens 2";
    bool send_camera = true;       ///< send the unit-ray table in HELLO
    bool send_roi = true;          ///< a world-frame sphere around the anatomy, as a user marks it
    double roi_radius_factor = 0.6;  ///< × the model's bounding-box diagonal
    bool send_tool_points = true;  ///< tool-traced points on the visible anatomy (world frame)
    int tool_points = 100;         ///< a traced path: about as many as a user collects in a minute
    double tool_noise_mm = 0.3;    ///< tracked tool tip error
    /// Tool points traced this far off the surface, along its outward normal (a tool held above
    /// the skin): what an implausible correction is fitted from.
    double tool_offset_mm = 0.0;
    int repeat = 1;                ///< play the rendered frames this many times (long sessions)
    bool realtime = true;          ///< at the scenario's fps; else as fast as the socket takes them
    double linger_s = 3.0;         ///< wait this long for the last POSEs
    std::uint64_t seed = 7;
};

struct SimulatedSession {
    std::vector<FrameOutcome> frames;
    ReportContext context;
    std::vector<std::string> status;       ///< STATUS texts received
    std::vector<ErrorMessage> errors;      ///< ERRORs received
    double render_s = 0.0;
};

/// What the simulated user does before streaming: marks a world-frame sphere around the
/// anatomy and traces points on it with a tracked tool (each only when `options` says so).
struct SimulatedUserInputs {
    std::optional<RoiMessage> roi;
    std::optional<ToolPointsMessage> tool_points;
};
[[nodiscard]] SimulatedUserInputs simulated_user_inputs(const sim::Simulator& simulator, const sim::SimulatedFrame& first,
                                                        const PointCloud& model, const CameraModel& camera,
                                                        const SimulatedHeadsetOptions& options);

/// Renders `simulator.scenario().frames` frames, connects and plays them. `model` is the
/// prepared model cloud (model frame) the tool points are traced from. Throws
/// std::runtime_error when it cannot connect or the server refuses HELLO.
[[nodiscard]] SimulatedSession run_simulated_headset(const sim::Simulator& simulator, const PointCloud& model,
                                                     const CameraModel& camera, std::shared_ptr<const CameraModel> camera_to_send,
                                                     const SimulatedHeadsetOptions& options,
                                                     const std::function<void(const std::string&)>& progress = {});

}  // namespace easyreg::net
