#pragma once
// Scoring a session against ground truth: the report `simulate --connect` and `replay`
// print (stable keys: docs/benchmarks.md, "Session report").
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/tracking/tracking_state.hpp"
#include "easyreg/types.hpp"

namespace easyreg::net {

/// One frame of a session as the headset saw it.
struct FrameOutcome {
    std::uint64_t sequence = 0;
    double t_s = 0.0;                      ///< scenario time of the frame
    std::optional<Pose> T_camera_model_truth;
    std::size_t anatomy_pixels = 0;        ///< visible anatomy pixels (0: unknown)
    bool answered = false;                 ///< a POSE came back for it
    TrackingState state = TrackingState::searching;
    PoseReason reason = PoseReason::none;
    bool pose_valid = false;
    bool registered = false;              ///< global registration ran on this frame
    bool catch_up = false;
    Pose T_camera_model = Pose::Identity();
    double server_latency_ms = 0.0;        ///< frame received → POSE sent, by the server's clock
    std::optional<double> round_trip_ms;   ///< frame sent → POSE received, by the headset's
    std::optional<double> answered_s;      ///< when the POSE arrived, seconds after the first frame was sent
};

struct ReportContext {
    Vec3 model_centre = Vec3::Zero();  ///< model frame, where translation error is measured
    std::optional<double> registration_ms;  ///< from the server's "registered" STATUS
    double wrong_threshold_mm = 5.0;
};

/// The report as a JSON object (text). Occlusions are found from anatomy_pixels: frames with
/// under 5 % of the session's median visible anatomy are fully occluded.
[[nodiscard]] std::string session_report_json(const std::vector<FrameOutcome>& frames, const ReportContext& context);

}  // namespace easyreg::net
