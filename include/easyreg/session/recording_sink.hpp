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
#include <mutex>
#include <string>
#include <deque>

#include "easyreg/io/recording.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::session {

class RecordingSink : public SessionSink {
public:
    /// `report`: where a failure is told (SessionCore::report); may be empty. Creates the
    /// recording's two files at once, so an unwritable path fails here (OutputError), not at
    /// the first frame; an existing recording is never replaced unless `overwrite` (else
    /// OutputError naming it). Files nothing was recorded into are removed at close.
    RecordingSink(std::filesystem::path path, std::string metadata_json = "{}",
                  std::function<void(StatusEvent)> report = {}, bool overwrite = false);
    ~RecordingSink() override;

    void on_event(const SessionEvent& event, std::uint64_t connection) override;
    void on_frame(const SessionFrame& frame) override;
    void on_close() override;
    [[nodiscard]] std::uint64_t frames_recorded() const { return recorded_; }
    /// Why recording stopped early (empty while it works); read after the core closed it.
    [[nodiscard]] std::string failure() const;
    /// Events held until the first frame opens the recording, at most this many bytes; beyond,
    /// the oldest go (counted, and said in the events file and in a status error).
    static constexpr std::size_t kMaxPendingEventBytes = 16u << 20;

private:
    void open(const SessionFrame& first);
    void flush_events();
    void fail(const std::string& why);

    std::filesystem::path path_;
    std::string metadata_;
    std::function<void(StatusEvent)> report_;
    std::unique_ptr<RecordingWriter> writer_;
    std::ofstream events_;
    std::deque<std::string> pending_events_;  ///< oldest out first when over the bound
    std::size_t pending_event_bytes_ = 0;
    std::uint64_t events_dropped_ = 0;
    bool closed_ = false;
    mutable std::mutex failure_mutex_;
    std::string failure_;
    std::atomic<std::uint64_t> recorded_{0};
};

}  // namespace easyreg::session
