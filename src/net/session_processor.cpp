#include "easyreg/net/session_processor.hpp"

#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/errors.hpp"

namespace easyreg::net {
namespace {

using nlohmann::json;

json pose_json(const Pose& T) {
    json rows = json::array();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) rows.push_back(T.matrix()(r, c));
    return rows;
}

Pose pose_from(const json& j) {
    if (!j.is_array() || j.size() != 12) throw std::invalid_argument("a pose is 12 numbers (rows 0-2, row-major)");
    Pose T = Pose::Identity();
    for (int i = 0; i < 12; ++i) T.matrix()(i / 4, i % 4) = j.at(i).get<double>();
    return T;
}

json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 vec_from(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

json region_json(const Region& region) {
    if (const auto* s = std::get_if<SphereRegion>(&region))
        return {{"shape", "sphere"}, {"center_mm", vec_json(s->center_mm)}, {"radius_mm", s->radius_mm}};
    if (const auto* b = std::get_if<BoxRegion>(&region))
        return {{"shape", "box"}, {"T_frame_box", pose_json(b->T_frame_box)}, {"half_extent_mm", vec_json(b->half_extent_mm)}};
    return {{"shape", "none"}};
}

Region region_from(const json& j) {
    const auto shape = j.at("shape").get<std::string>();
    if (shape == "sphere") return SphereRegion{vec_from(j.at("center_mm")), j.at("radius_mm").get<double>()};
    if (shape == "box") return BoxRegion{pose_from(j.at("T_frame_box")), vec_from(j.at("half_extent_mm"))};
    if (shape == "none") return std::monostate{};
    throw std::invalid_argument("unknown region shape '" + shape + "'");
}

const char* frame_name(RegionFrame f) { return f == RegionFrame::world ? "world" : "camera"; }
RegionFrame frame_from(const std::string& s) { return s == "world" ? RegionFrame::world : RegionFrame::camera; }

const char* command_name(Command c) {
    switch (c) {
        case Command::register_now: return "register";
        case Command::reset: return "reset";
        case Command::pause: return "pause";
        case Command::resume: return "resume";
    }
    return "?";
}

Command command_from(const std::string& s) {
    for (Command c : {Command::register_now, Command::reset, Command::pause, Command::resume})
        if (s == command_name(c)) return c;
    throw std::invalid_argument("unknown command '" + s + "'");
}

json event_json(const SessionEvent& event) {
    struct Visitor {
        json operator()(const SessionStart& e) const {
            json j = {{"type", "session_start"}, {"camera_from_headset", e.camera != nullptr}};
            if (e.T_rig_camera) j["T_rig_camera"] = pose_json(*e.T_rig_camera);
            return j;
        }
        json operator()(const RoiMessage& e) const {
            return {{"type", "roi"}, {"frame", frame_name(e.frame)}, {"region", region_json(e.region)}};
        }
        json operator()(const ToolPointsMessage& e) const {
            json pts = json::array();
            for (const auto& p : e.points_mm) pts.push_back(vec_json(p));
            return {{"type", "tool_points"}, {"frame", frame_name(e.frame)}, {"points_mm", pts}};
        }
        json operator()(const CommandMessage& e) const { return {{"type", "command"}, {"command", command_name(e.command)}}; }
    };
    return std::visit(Visitor{}, event);
}

SessionEvent event_from(const json& j) {
    const auto type = j.at("type").get<std::string>();
    if (type == "session_start") {
        SessionStart s;
        if (j.contains("T_rig_camera")) s.T_rig_camera = pose_from(j.at("T_rig_camera"));
        return s;
    }
    if (type == "roi") return RoiMessage{region_from(j.at("region")), frame_from(j.at("frame").get<std::string>())};
    if (type == "tool_points") {
        ToolPointsMessage m;
        m.frame = frame_from(j.at("frame").get<std::string>());
        for (const auto& p : j.at("points_mm")) m.points_mm.push_back(vec_from(p));
        return m;
    }
    if (type == "command") return CommandMessage{command_from(j.at("command").get<std::string>())};
    throw std::invalid_argument("unknown event type '" + type + "'");
}

}  // namespace

std::filesystem::path events_path(const std::filesystem::path& recording) {
    return recording.string() + ".events.jsonl";
}

std::vector<RecordedEvent> read_events(const std::filesystem::path& recording) {
    std::vector<RecordedEvent> out;
    const auto path = events_path(recording);
    std::ifstream in(path);
    if (!in) return out;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty()) continue;
        try {
            const json j = json::parse(line);
            out.push_back({j.at("before_frame").get<std::uint64_t>(), event_from(j.at("event"))});
        } catch (const std::exception& e) {
            // A crash can cut the last line short; anything else is damage worth naming.
            if (in.peek() == EOF) break;
            throw InputError(path.string() + " line " + std::to_string(n) + ": " + e.what());
        }
    }
    return out;
}

SessionProcessor::SessionProcessor(TrackingPipeline& pipeline, std::filesystem::path record, std::string metadata_json)
    : pipeline_(pipeline),
      record_path_(std::move(record)),
      metadata_(std::move(metadata_json)),
      server_camera_(pipeline.camera_ptr()),
      server_correction_(pipeline.correction()) {}

SessionProcessor::~SessionProcessor() {
    try {
        close();
    } catch (...) {
    }
}

void SessionProcessor::record_event(const SessionEvent& event) {
    if (record_path_.empty() || closed_) return;
    // Until the first frame opens the recording, events wait here: an existing recording of
    // the same name is never left beside a truncated events file.
    pending_events_.push_back(json{{"before_frame", recorded_}, {"event", event_json(event)}}.dump());
    flush_events();
}

void SessionProcessor::flush_events() {
    if (!events_.is_open()) return;
    for (const auto& line : pending_events_) events_ << line << '\n';
    pending_events_.clear();
    events_.flush();
}

void SessionProcessor::apply(const SessionEvent& event) {
    record_event(event);
    json status = {{"event", ""}};
    if (const auto* s = std::get_if<SessionStart>(&event)) {
        // A new headset session starts clean: its own camera (or the server's), no region, the
        // server's correction only, nothing pending from the last headset.
        pipeline_.set_camera(s->camera ? s->camera : server_camera_);
        pipeline_.set_T_rig_camera(s->T_rig_camera.value_or(Pose::Identity()));
        pipeline_.set_region(std::monostate{}, RegionFrame::camera);
        pipeline_.set_correction(server_correction_);
        pending_tool_points_.reset();
        pipeline_.reset();
        return;
    }
    if (const auto* r = std::get_if<RoiMessage>(&event)) {
        pipeline_.set_region(r->region, r->frame);
        pipeline_.request_registration();
        status = {{"event", "roi_set"}, {"frame", frame_name(r->frame)}, {"region", region_json(r->region)}};
    } else if (const auto* t = std::get_if<ToolPointsMessage>(&event)) {
        pending_tool_points_ = *t;  // fitted against the next frame's surface
        status = {{"event", "tool_points"}, {"points", t->points_mm.size()}, {"message", "fitting against the next frame"}};
    } else if (const auto* c = std::get_if<CommandMessage>(&event)) {
        switch (c->command) {
            case Command::register_now: pipeline_.request_registration(); break;
            case Command::reset: pipeline_.reset(); break;
            case Command::pause: pipeline_.set_paused(true); break;
            case Command::resume: pipeline_.set_paused(false); break;
        }
        status = {{"event", "command"}, {"command", command_name(c->command)}};
    }
    status_.push_back(status.dump());
}

void SessionProcessor::record(const Frame& frame, bool dropped) {
    if (record_path_.empty() || closed_) return;
    try {
        if (!writer_) {
            json meta = json::parse(metadata_, nullptr, false);
            if (meta.is_discarded() || !meta.is_object()) meta = json::object();
            meta["events"] = events_path(record_path_).filename().string();
            writer_ = std::make_unique<RecordingWriter>(record_path_, pipeline_.camera(), meta.dump());
            events_.open(events_path(record_path_), std::ios::trunc);
            if (!events_) throw OutputError(events_path(record_path_).string() + ": cannot write");
            flush_events();
        }
        writer_->append(frame, std::nullopt, dropped);
        ++recorded_;
    } catch (const OutputError& e) {
        // A full disk must not stop tracking: recording ends, the session goes on, and the
        // headset is told once.
        closed_ = true;
        writer_.reset();
        if (events_.is_open()) events_.close();
        status_.push_back(json{{"event", "error"}, {"message", std::string("recording stopped: ") + e.what()}}
                              .dump(-1, ' ', false, json::error_handler_t::replace));
    }
}

void SessionProcessor::fit_pending_tool_points(const Frame& frame) {
    if (!pending_tool_points_) return;
    const ToolPointsMessage t = std::move(*pending_tool_points_);
    pending_tool_points_.reset();
    json status;
    try {
        const DepthCorrectionFit fit = pipeline_.fit_correction(frame, t.points_mm, t.frame);
        pipeline_.request_registration();  // the corrected surface registers better
        status = {{"event", "correction_applied"}, {"tool_points", fit.tool_points}, {"paired", fit.paired},
                  {"median_before_mm", fit.before.median_mm()}, {"median_after_mm", fit.after.median_mm()},
                  {"reduction", fit.reduction},
                  {"translation_mm", vec_json(fit.correction.T_corrected_measured.translation())},
                  {"rotation_deg", rotation_angle_deg(fit.correction.T_corrected_measured.linear())}};
    } catch (const std::invalid_argument& e) {
        status = {{"event", "correction_failed"}, {"message", e.what()}};
    }
    status_.push_back(status.dump());
}

FrameResult SessionProcessor::process(const Frame& frame) {
    record(frame, false);
    fit_pending_tool_points(frame);  // before the frame, so it registers on the corrected surface
    FrameResult r = pipeline_.process(frame);
    if (r.registered && r.pose_valid)
        status_.push_back(json{{"event", "registered"}, {"registration_ms", r.registration_ms},
                               {"frame_sequence", r.frame_sequence}, {"rmse_mm", r.rmse_mm}}.dump());
    return r;
}

void SessionProcessor::drop(const Frame& frame) { record(frame, true); }

std::vector<std::string> SessionProcessor::take_status() {
    std::vector<std::string> out;
    out.swap(status_);
    return out;
}

void SessionProcessor::close() {
    closed_ = true;
    if (writer_) {
        writer_->close();
        writer_.reset();
    }
    if (events_.is_open()) events_.close();
}

}  // namespace easyreg::net
