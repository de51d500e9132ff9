#pragma once
// The session core: the one loop behind `serve`, `replay` and every other way a session
// runs. It takes frames and events from a FrameSource, runs the TrackingPipeline, and hands
// one SessionFrame per frame and the status events to every attached sink (docs/architecture.md,
// "Sources, the session core, sinks"). A new input is a new FrameSource, a new output a new
// SessionSink; neither copies this loop.
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include "easyreg/session/sink.hpp"
#include "easyreg/session/source.hpp"
#include "easyreg/tracking/pipeline.hpp"

namespace easyreg::session {

struct SessionCoreParams {
    double status_interval_s = 1.0;  ///< StatusTick period while a live source runs
};

/// Counts for one headset session (they start over at each SessionStart).
struct SessionCounts {
    std::uint64_t frames_received = 0, frames_processed = 0, frames_dropped = 0, frames_overflowed = 0,
                  catch_up_frames = 0;
    TrackingState state = TrackingState::searching;
    double rmse_mm = 0;
};

class SessionCore {
public:
    /// The pipeline's camera and correction at construction are the server's: every new
    /// headset session starts from them.
    explicit SessionCore(TrackingPipeline& pipeline, SessionCoreParams params = {});
    ~SessionCore();
    SessionCore(const SessionCore&) = delete;
    SessionCore& operator=(const SessionCore&) = delete;

    /// Before run(). Each sink gets its own thread and bounded queue.
    void add_sink(std::shared_ptr<SessionSink> sink, SinkOptions options = {});
    /// Until the source ends; then every sink is drained and closed. Call once.
    void run(FrameSource& source);
    /// Thread-safe: a status event from outside the loop (a source, a sink's failure) for
    /// every sink, in order with the loop's own.
    void report(StatusEvent event, std::uint64_t connection = 0);
    /// Thread-safe: an input event from outside the source (a viewer's region or command with
    /// frames from hl2ss or a replay), applied after the loop's current batch as the current
    /// headset session's.
    void submit(SessionEvent event);

    [[nodiscard]] SessionCounts counts() const;           ///< the current headset session
    [[nodiscard]] SessionCounts lifetime_counts() const;  ///< since the core started
    [[nodiscard]] std::vector<SinkCounts> sink_counts() const;
    [[nodiscard]] TrackingPipeline& pipeline() { return pipeline_; }

private:
    struct SinkRunner;
    void loop(FrameSource& source);
    void apply(const SourceEvent& event);
    void apply_event(const SourceEvent& event);
    void run_pipeline(SessionFrame& out, const Frame& frame, std::uint64_t connection);
    void finish_frame(const SessionFrame& out, bool processed);
    void drain_sinks();
    /// Processes (or, `process` false, only passes on as dropped) one frame; true when it
    /// registered.
    bool process_frame(SourceFrame&& frame, bool process, bool catch_up);
    void emit_status(StatusEvent event, std::uint64_t connection);
    void deliver_reported();
    void apply_submitted();
    void status_tick(bool live);
    void fit_pending_tool_points(const Frame& frame);
    void check_ticks(const Frame& frame, std::uint64_t connection);

    TrackingPipeline& pipeline_;
    SessionCoreParams params_;
    std::vector<std::unique_ptr<SinkRunner>> sinks_;
    bool blocking_ = false;  ///< sinks make the loop wait instead of dropping (not live)

    std::shared_ptr<const CameraModel> server_camera_;
    std::optional<DepthCorrection> server_correction_;
    std::optional<ToolPointsMessage> pending_tool_points_;
    std::uint64_t connection_ = 0;  ///< the current headset session's connection
    std::optional<std::int64_t> last_ticks_;
    bool ticks_warned_ = false;

    mutable std::mutex counts_mutex_;
    SessionCounts counts_, lifetime_;
    std::vector<double> latency_window_ms_;
    Clock::time_point last_tick_ = Clock::now();
    std::uint64_t received_at_tick_ = 0, processed_at_tick_ = 0;

    bool defer_status_ = false;
    std::vector<std::pair<StatusEvent, std::uint64_t>> deferred_;
    std::mutex reported_mutex_;
    std::vector<std::pair<StatusEvent, std::uint64_t>> reported_;
    std::mutex submitted_mutex_;
    std::vector<SessionEvent> submitted_;
    std::string camera_source_, camera_warning_;
    TrackingState reported_state_ = TrackingState::searching;  ///< the last StateChanged said this
};

}  // namespace easyreg::session
