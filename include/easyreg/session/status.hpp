#pragma once
// Typed status events: what the session core (and its sources and sinks) tell the user
// besides poses. One JSON writer (`status_to_json`) makes the STATUS message text, the log
// line and the events shown by viewers; docs/protocol.md lists the keys.
#include <cstdint>
#include <string>
#include <variant>

#include "easyreg/core/roi.hpp"
#include "easyreg/session/events.hpp"
#include "easyreg/tracking/tracking_state.hpp"

namespace easyreg::session {

/// Once a second while a source is live: the current headset session's figures.
struct StatusTick {
    TrackingState state = TrackingState::searching;
    double input_fps = 0, processed_fps = 0;
    std::uint64_t frames_received = 0, frames_processed = 0;
    std::uint64_t frames_dropped = 0;     ///< replaced by a newer frame before processing (recorded)
    std::uint64_t frames_overflowed = 0;  ///< lost from a full input queue (not recorded)
    double latency_ms_median = 0;         ///< frame received → pose ready, over the last interval
    double rmse_mm = 0;                   ///< of the last processed frame
    std::string camera;                   ///< SessionStart::camera_source (omitted when empty)
    std::string warning;                  ///< SessionStart::camera_warning (omitted when empty)
    std::string correction_refused;       ///< why the last fitted correction was refused (omitted when empty)
};
struct RoiSet {
    Region region;
    RegionFrame frame = RegionFrame::camera;
};
struct ToolPointsReceived {
    std::size_t points = 0;
};
struct CommandApplied {
    Command command = Command::register_now;
};
struct CorrectionApplied {
    int tool_points = 0, paired = 0;
    double median_before_mm = 0, median_after_mm = 0, reduction = 0;
    Vec3 translation_mm = Vec3::Zero();
    double rotation_deg = 0;
    double range_offset_mm = 0;  ///< subtracted along each ray before the rotation and translation
    double incidence_mm = 0;     ///< DepthCorrection::incidence_mm: the range error's growth with tilt
};
struct CorrectionFailed {
    std::string message;
};
/// A global registration passed the gate.
struct Registered {
    double registration_ms = 0;
    std::uint64_t frame_sequence = 0;
    double rmse_mm = 0;
};
/// The tracking state changed (SEARCHING → TRACKING, TRACKING → LOST, …).
struct StateChanged {
    TrackingState from = TrackingState::searching, to = TrackingState::searching;
    PoseReason reason = PoseReason::none;
    std::uint64_t frame_sequence = 0;  ///< the first frame in the new state (0: an event changed it)
    std::int64_t host_ticks = 0;       ///< that frame's
};
/// Something failed that the user should know about; the session goes on.
struct SessionError {
    std::string message;
};
/// Nothing failed, but a result may be wrong for a reason the user can remove (a camera
/// table that is not this device's).
struct SessionWarning {
    std::string message;
};

using StatusEvent = std::variant<StatusTick, RoiSet, ToolPointsReceived, CommandApplied, CorrectionApplied,
                                 CorrectionFailed, Registered, StateChanged, SessionError, SessionWarning>;

/// One JSON object with an "event" key ("status", "roi_set", "tool_points", "command",
/// "correction_applied", "correction_failed", "registered", "state", "error", "warning"). Invalid UTF-8
/// in messages is replaced, never thrown.
[[nodiscard]] std::string status_to_json(const StatusEvent& event);

}  // namespace easyreg::session
