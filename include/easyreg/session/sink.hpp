#pragma once
// A result sink of the session core: it receives, in order, the session's input events, one
// typed result per frame and the status events. The core calls a sink from that sink's own
// thread through a bounded queue, so a slow sink (a disk, a viewer, a network peer) never
// slows tracking: with a live source the oldest queued frames are dropped and counted; with
// a recording as the source the core waits instead, so nothing is lost.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/session/events.hpp"
#include "easyreg/session/status.hpp"
#include "easyreg/tracking/pipeline.hpp"

namespace easyreg::session {

using Clock = std::chrono::steady_clock;

/// One frame's outcome, shared (not copied) by every sink.
struct SessionFrame {
    std::shared_ptr<const Frame> frame;
    std::optional<FrameResult> result;  ///< empty: a newer frame replaced it (or shutdown), not processed
    bool catch_up = false;              ///< it waited while registration ran
    Clock::time_point received;         ///< when the source had it
    double latency_ms = 0;              ///< received → result ready
    std::uint64_t connection = 0;       ///< which headset connection it came from (0: none)
    std::optional<Pose> T_camera_model_truth;   ///< ground truth, when the source knows it
    std::shared_ptr<const CameraModel> camera;  ///< the camera the frame was processed with
    Pose T_rig_camera = Pose::Identity();
    std::optional<DepthCorrection> correction;  ///< in force for this frame (camera frame)
    Region region;                              ///< the user's region, in `region_frame`
    RegionFrame region_frame = RegionFrame::camera;
};

class SessionSink {
public:
    virtual ~SessionSink() = default;
    virtual void on_event(const SessionEvent& /*event*/, std::uint64_t /*connection*/) {}
    virtual void on_frame(const SessionFrame& /*frame*/) {}
    virtual void on_status(const StatusEvent& /*status*/, std::uint64_t /*connection*/) {}
    /// The source ended; everything queued was delivered. Last call.
    virtual void on_close() {}
};

struct SinkOptions {
    std::string name = "sink";     ///< for counts and messages
    std::size_t max_queued_frames = 4;
};

struct SinkCounts {
    std::string name;
    std::uint64_t frames_delivered = 0, frames_dropped = 0, failures = 0;
};

}  // namespace easyreg::session
