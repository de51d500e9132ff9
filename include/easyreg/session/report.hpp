#pragma once
// Scoring a session against ground truth: the report `simulate --connect`, `replay` and
// `bench session` print (stable keys: docs/benchmarks.md, "Session report"). A struct with
// one JSON writer; callers read the struct, never its JSON.
#include <cstdint>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/core/types.hpp"
#include "easyreg/session/sink.hpp"
#include "easyreg/tracking/tracking_state.hpp"

namespace easyreg::session {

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

/// Median, p95, p99, max and count of a sample; empty sample: n = 0 and no values.
struct Spread {
    std::optional<double> median, p95, p99, max;
    std::size_t n = 0;
};

struct OcclusionReport {
    std::size_t start_frame = 0, end_frame = 0, frames = 0;
    std::optional<std::size_t> lost_after_frames;  ///< frames until a POSE said not TRACKING
    std::optional<double> tracking_again_after_s;   ///< after the anatomy is visible again
};

struct SessionReport {
    std::size_t frames_sent = 0, frames_processed = 0, frames_dropped = 0;
    struct {
        std::optional<double> time_ms, first_tracking_s, rotation_error_deg, translation_error_mm;
        std::optional<std::size_t> first_tracking_frame;
    } registration;
    Spread latency_ms, round_trip_ms, translation_error_mm, rotation_error_deg, registration_frame_latency_ms;
    std::size_t tracked_frames = 0, lost_frames = 0, searching_frames = 0, catch_up_frames = 0,
                registration_frames = 0, recoveries = 0, wrong_but_tracking = 0;
    std::map<std::string, int> not_tracking_reasons;
    std::vector<OcclusionReport> occlusions;
};

/// Occlusions are found from anatomy_pixels: frames with under 5 % of the session's median
/// visible anatomy are fully occluded.
[[nodiscard]] SessionReport score_session(const std::vector<FrameOutcome>& frames, const ReportContext& context);
/// The report's JSON object (docs/benchmarks.md keys).
[[nodiscard]] nlohmann::json report_to_json(const SessionReport& report);

/// What a processed frame's result says (state, reason, pose, flags, latency received →
/// result, ground truth when the frame carried it); time and sequence are the caller's to
/// refine. `frame.result` must be set.
[[nodiscard]] FrameOutcome outcome_of(const SessionFrame& frame);

/// Collects the outcomes of a session run by the core (replay, simulator source) for scoring.
/// Frames that were not processed are left out, as a replay skips them.
class ReportSink : public SessionSink {
public:
    void on_frame(const SessionFrame& frame) override;
    void on_status(const StatusEvent& status, std::uint64_t connection) override;
    /// After the core's run returned.
    [[nodiscard]] std::vector<FrameOutcome> outcomes() const;
    [[nodiscard]] std::optional<double> registration_ms() const;
    [[nodiscard]] bool has_truth() const;

private:
    mutable std::mutex mutex_;
    std::vector<FrameOutcome> outcomes_;
    std::optional<std::int64_t> first_ticks_;
    std::optional<double> registration_ms_;
};

}  // namespace easyreg::session
