#include "easyreg/session/recording_sink.hpp"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/session/events_file.hpp"

namespace easyreg::session {

using nlohmann::json;

namespace {

std::string size_text(const std::filesystem::path& p) {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(p, ec);
    if (ec) return "";
    return " (" + std::to_string(bytes / 1000000.0).substr(0, 5) + " MB)";
}

/// Creates `path` (exclusively unless `overwrite`): the check that the recording can be
/// written at all, and the guarantee that an existing one is never truncated by a restart.
void reserve(const std::filesystem::path& path, bool overwrite) {
    std::error_code ec;
    if (!overwrite && std::filesystem::exists(path, ec))
        throw OutputError(path.string() + " exists" + size_text(path) +
                          ": a recording is never overwritten; choose another name or pass --overwrite");
    std::FILE* f = std::fopen(path.string().c_str(), overwrite ? "wb" : "wbx");
    if (!f) throw OutputError(path.string() + ": cannot create the recording: " + std::strerror(errno));
    std::fclose(f);
}

}  // namespace

RecordingSink::RecordingSink(std::filesystem::path path, std::string metadata_json, std::function<void(StatusEvent)> report,
                             bool overwrite)
    : path_(std::move(path)), metadata_(std::move(metadata_json)), report_(std::move(report)) {
    const auto events = events_path(path_);
    std::error_code ec;
    if (!overwrite && std::filesystem::exists(events, ec))
        throw OutputError(events.string() + " exists: it belongs to a recording, which is never overwritten; choose another "
                                            "name or pass --overwrite");
    reserve(path_, overwrite);
    try {
        reserve(events, overwrite);
    } catch (...) {
        std::filesystem::remove(path_, ec);
        throw;
    }
}

std::string RecordingSink::failure() const {
    std::lock_guard lock(failure_mutex_);
    return failure_;
}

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
    pending_events_.push_back(
        dump_json(json{{"before_frame", recorded_.load()}, {"event", event_to_json(event)}}));
    pending_event_bytes_ += pending_events_.back().size();
    if (!events_.is_open()) {
        // A headset may send events for a long time before its first frame: hold a bounded
        // amount, oldest out first, and say what was lost.
        std::size_t dropped = 0;
        while (pending_event_bytes_ > kMaxPendingEventBytes && pending_events_.size() > 1) {
            pending_event_bytes_ -= pending_events_.front().size();
            pending_events_.pop_front();
            ++dropped;
        }
        if (dropped > 0 && events_dropped_ == 0 && report_)
            report_(SessionError{"recording: more than 16 MB of events arrived before the first frame; the oldest are not "
                                 "recorded (counted in the events file)"});
        events_dropped_ += dropped;
    }
    try {
        flush_events();
    } catch (const std::exception& e) {
        fail(e.what());
    }
}

void RecordingSink::flush_events() {
    if (!events_.is_open()) return;
    if (events_dropped_ > 0)
        events_ << dump_json(json{{"before_frame", 0}, {"events_not_recorded", std::exchange(events_dropped_, 0)}}) << '\n';
    for (const auto& line : pending_events_) events_ << line << '\n';
    pending_events_.clear();
    pending_event_bytes_ = 0;
    events_.flush();
    if (!events_) throw OutputError(events_path(path_).string() + ": write failed");
}

void RecordingSink::open(const SessionFrame& first) {
    json meta = parse_json_or_discarded(metadata_);
    if (meta.is_discarded() || !meta.is_object()) meta = json::object();
    meta["events"] = events_path(path_).filename().string();
    meta["T_rig_camera"] = pose_to_json(first.T_rig_camera);
    writer_ = std::make_unique<RecordingWriter>(path_, *first.camera, dump_json(meta));
    events_.open(events_path(path_), std::ios::trunc);
    if (!events_) throw OutputError(events_path(path_).string() + ": cannot write");
}

void RecordingSink::fail(const std::string& why) {
    // A full disk must not stop tracking: recording ends, the session goes on, and the
    // headset is told once.
    closed_ = true;
    writer_.reset();
    if (events_.is_open()) events_.close();
    {
        std::lock_guard lock(failure_mutex_);
        failure_ = why + " (after " + std::to_string(recorded_.load()) + " frames)";
    }
    if (report_) report_(SessionError{"recording stopped: " + why + "; frames from now on are NOT recorded"});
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
    if (recorded_ == 0) {  // the files reserved at start hold nothing: leave no empty recording
        std::error_code ec;
        if (std::filesystem::file_size(path_, ec) == 0 && !ec) std::filesystem::remove(path_, ec);
        if (std::filesystem::file_size(events_path(path_), ec) == 0 && !ec) std::filesystem::remove(events_path(path_), ec);
    }
}

}  // namespace easyreg::session
