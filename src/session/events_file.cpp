#include "easyreg/session/events_file.hpp"

#include <fstream>

#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/json_codec.hpp"

namespace easyreg::session {
namespace {

using nlohmann::json;

const char* frame_name(RegionFrame f) { return f == RegionFrame::world ? "world" : "camera"; }

RegionFrame frame_from(const std::string& s) {
    if (s == "world") return RegionFrame::world;
    if (s == "camera") return RegionFrame::camera;
    throw std::invalid_argument("frame '" + s + "' is not camera or world");
}

Command command_from(const std::string& s) {
    for (Command c : {Command::register_now, Command::reset, Command::pause, Command::resume, Command::snapshot})
        if (s == command_name(c)) return c;
    throw std::invalid_argument("unknown command '" + s + "'");
}

struct ToJson {
    json operator()(const SessionStart& e) const {
        json j = {{"type", "session_start"}, {"camera_from_headset", e.camera != nullptr}};
        if (e.T_rig_camera) j["T_rig_camera"] = pose_to_json(*e.T_rig_camera);
        return j;
    }
    json operator()(const RoiMessage& e) const {
        return {{"type", "roi"}, {"frame", frame_name(e.frame)}, {"region", region_to_json(e.region)}};
    }
    json operator()(const ToolPointsMessage& e) const {
        json pts = json::array();
        for (const auto& p : e.points_mm) pts.push_back(vec3_to_json(p));
        return {{"type", "tool_points"}, {"frame", frame_name(e.frame)}, {"points_mm", pts}};
    }
    json operator()(const CommandMessage& e) const { return {{"type", "command"}, {"command", command_name(e.command)}}; }
    json operator()(const SessionEnd&) const { return {{"type", "session_end"}}; }
};

}  // namespace

std::filesystem::path events_path(const std::filesystem::path& recording) {
    return recording.string() + ".events.jsonl";
}

json event_to_json(const SessionEvent& event) { return std::visit(ToJson{}, event); }

SessionEvent event_from_json(const json& j) {
    StrictObject o(j, "event.");
    const auto type = o.require_as<std::string>("type");
    SessionEvent out;
    if (type == "session_start") {
        SessionStart s;
        o.allow({"camera_from_headset"});  // the table itself is the recording's camera
        if (o.has("T_rig_camera")) s.T_rig_camera = pose_from_json(o.require("T_rig_camera"), "event.T_rig_camera");
        out = s;
    } else if (type == "roi") {
        out = RoiMessage{region_from_json(o.require("region"), "event.region"), frame_from(o.require_as<std::string>("frame"))};
    } else if (type == "tool_points") {
        ToolPointsMessage m;
        m.frame = frame_from(o.require_as<std::string>("frame"));
        const json& pts = o.require("points_mm");
        if (!pts.is_array()) throw std::invalid_argument("event.points_mm must be an array");
        for (const auto& p : pts) m.points_mm.push_back(vec3_from_json(p, "event.points_mm[]"));
        out = m;
    } else if (type == "session_end") {
        out = SessionEnd{};
    } else if (type == "command") {
        out = CommandMessage{command_from(o.require_as<std::string>("command"))};
    } else {
        throw std::invalid_argument("unknown event type '" + type + "'");
    }
    o.finish();
    return out;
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
            const json j = parse_json(line, "JSON");
            StrictObject o(j, "");
            const auto before = o.require_as<std::uint64_t>("before_frame");
            if (o.has("events_not_recorded")) {  // the recorder held too many before the first frame
                (void)o.require_as<std::uint64_t>("events_not_recorded");
                o.finish();
                continue;
            }
            out.push_back({before, event_from_json(o.require("event"))});
            o.finish();
        } catch (const std::exception& e) {
            // A crash can cut the last line short; anything else is damage worth naming.
            if (in.peek() == EOF) break;
            throw InputError(path.string() + " line " + std::to_string(n) + ": " + e.what());
        }
    }
    return out;
}

}  // namespace easyreg::session
