#pragma once
// `serve --record`: every frame the session received (processed or dropped, the latter
// flagged) into an .ereg, and the session's input events into `<REC>.events.jsonl`, so the
// recording replays to the served poses. The recording opens at the first frame with the
// camera in use then, and its metadata carries T_rig_camera. If writing fails, recording
// stops (a status event says so) and tracking goes on.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "easyreg/io/recording.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::session {

class RecordingSink : public SessionSink {
public:
    /// `report`: where a failure is told (SessionCore::report); may be empty.
    RecordingSink(std::filesystem::path path, std::string metadata_json = "{}",
                  std::function<void(StatusEvent)> report = {});
    ~RecordingSink() override;

    void on_event(const SessionEvent& event, std::uint64_t connection) override;
    void on_frame(const SessionFrame& frame) override;
    void on_close() override;
    [[nodiscard]] std::uint64_t frames_recorded() const { return recorded_; }

private:
    void open(const SessionFrame& first);
    void flush_events();
    void fail(const std::string& why);

    std::filesystem::path path_;
    std::string metadata_;
    std::function<void(StatusEvent)> report_;
    std::unique_ptr<RecordingWriter> writer_;
    std::ofstream events_;
    std::vector<std::string> pending_events_;
    bool closed_ = false;
    std::atomic<std::uint64_t> recorded_{0};
};

}  // namespace easyreg::session
