#pragma once
// The processing side of a session, shared by `serve` (its processing thread) and `replay`:
// headset events and frames go through the tracking pipeline in arrival order, every frame
// (processed or dropped) and every event is recorded, so a recording replays to the same
// poses. The events sit beside the recording in `<REC>.events.jsonl` (docs/protocol.md).
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "easyreg/net/protocol.hpp"
#include "easyreg/recording.hpp"
#include "easyreg/tracking/pipeline.hpp"

namespace easyreg::net {

/// A new headset session: the pipeline starts over (the headset's world frame may differ).
struct SessionStart {
    std::shared_ptr<const CameraModel> camera;  ///< the headset's table, or null to keep the server's
    std::optional<Pose> T_rig_camera;
};

using SessionEvent = std::variant<SessionStart, RoiMessage, ToolPointsMessage, CommandMessage>;

/// The events file beside a recording.
[[nodiscard]] std::filesystem::path events_path(const std::filesystem::path& recording);

struct RecordedEvent {
    std::uint64_t before_frame = 0;  ///< index of the first record after the event
    SessionEvent event;
};
/// Reads `<REC>.events.jsonl`; an absent file is no events. Throws InputError naming the line.
[[nodiscard]] std::vector<RecordedEvent> read_events(const std::filesystem::path& recording);

class SessionProcessor {
public:
    /// `record`: where to record (empty: no recording). The recording and its events file are
    /// opened at the first frame, with the camera in use then; if writing fails, recording
    /// stops (a STATUS says so) and processing goes on.
    SessionProcessor(TrackingPipeline& pipeline, std::filesystem::path record = {}, std::string metadata_json = "{}");
    ~SessionProcessor();

    void apply(const SessionEvent& event);
    /// Records and processes one frame.
    [[nodiscard]] FrameResult process(const Frame& frame);
    /// Records a frame that a newer one replaced before it could be processed.
    void drop(const Frame& frame);
    /// STATUS texts (JSON) produced since the last call: events applied, corrections fitted.
    [[nodiscard]] std::vector<std::string> take_status();
    void close();  ///< closes the recording intact
    [[nodiscard]] std::uint64_t frames_recorded() const { return recorded_; }
    [[nodiscard]] TrackingPipeline& pipeline() { return pipeline_; }

private:
    void record(const Frame& frame, bool dropped);
    void record_event(const SessionEvent& event);
    void fit_pending_tool_points(const Frame& frame);
    void flush_events();

    TrackingPipeline& pipeline_;
    std::filesystem::path record_path_;
    std::string metadata_;
    std::unique_ptr<RecordingWriter> writer_;
    std::ofstream events_;
    std::vector<std::string> pending_events_;
    bool closed_ = false;
    std::shared_ptr<const CameraModel> server_camera_;   ///< what a session without its own table uses
    std::optional<DepthCorrection> server_correction_;   ///< `serve --correction`, restored per session
    std::uint64_t recorded_ = 0;
    std::optional<ToolPointsMessage> pending_tool_points_;
    std::vector<std::string> status_;
};

}  // namespace easyreg::net
