#include "easyreg/session/recording_sink.hpp"

#include <nlohmann/json.hpp>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/session/events_file.hpp"

namespace easyreg::session {

using nlohmann::json;

RecordingSink::RecordingSink(std::filesystem::path path, std::string metadata_json, std::function<void(StatusEvent)> report)
    : path_(std::move(path)), metadata_(std::move(metadata_json)), report_(std::move(report)) {}

RecordingSink::~RecordingSink() {
    try {
        on_close();
    } catch (...) {
    }
}

void RecordingSink::on_event(const SessionEvent& event, std::uint64_t) {
    if (closed_) return;
    // Until the first frame opens the recording, events wait here: an existing recording of
    // the same name is never left beside a truncated events file.
    pending_events_.push_back(json{{"before_frame", recorded_.load()}, {"event", event_to_json(event)}}.dump());
    try {
        flush_events();
    } catch (const std::exception& e) {
        fail(e.what());
    }
}

void RecordingSink::flush_events() {
    if (!events_.is_open()) return;
    for (const auto& line : pending_events_) events_ << line << '\n';
    pending_events_.clear();
    events_.flush();
    if (!events_) throw OutputError(events_path(path_).string() + ": write failed");
}

void RecordingSink::open(const SessionFrame& first) {
    json meta = json::parse(metadata_, nullptr, false);
    if (meta.is_discarded() || !meta.is_object()) meta = json::object();
    meta["events"] = events_path(path_).filename().string();
    meta["T_rig_camera"] = pose_to_json(first.T_rig_camera);
    writer_ = std::make_unique<RecordingWriter>(path_, *first.camera, meta.dump());
    events_.open(events_path(path_), std::ios::trunc);
    if (!events_) throw OutputError(events_path(path_).string() + ": cannot write");
}

void RecordingSink::fail(const std::string& why) {
    // A full disk must not stop tracking: recording ends, the session goes on, and the
    // headset is told once.
    closed_ = true;
    writer_.reset();
    if (events_.is_open()) events_.close();
    if (report_) report_(SessionError{"recording stopped: " + why});
}

void RecordingSink::on_frame(const SessionFrame& f) {
    if (closed_ || !f.frame || !f.camera) return;
    try {
        if (!writer_) open(f);
        flush_events();
        writer_->append(*f.frame, std::nullopt, !f.result.has_value());
        ++recorded_;
    } catch (const std::exception& e) {
        fail(e.what());
    }
}

void RecordingSink::on_close() {
    if (closed_ && !writer_) return;
    closed_ = true;
    try {
        if (writer_) writer_->close();
    } catch (const std::exception& e) {
        if (report_) report_(SessionError{std::string("closing the recording: ") + e.what()});
    }
    writer_.reset();
    if (events_.is_open()) events_.close();
}

}  // namespace easyreg::session
