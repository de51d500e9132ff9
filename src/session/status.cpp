#include "easyreg/session/status.hpp"

#include <nlohmann/json.hpp>

#include "easyreg/io/json_text.hpp"
#include "easyreg/io/json_codec.hpp"

namespace easyreg::session {
namespace {

using nlohmann::json;

const char* frame_name(RegionFrame f) { return f == RegionFrame::world ? "world" : "camera"; }

struct ToJson {
    json operator()(const StatusTick& t) const {
        json j = {{"event", "status"}, {"state", state_name(t.state)}, {"input_fps", t.input_fps},
                {"processed_fps", t.processed_fps}, {"frames_received", t.frames_received},
                {"frames_processed", t.frames_processed}, {"dropped_frames", t.frames_dropped + t.frames_overflowed},
                {"overflowed_frames", t.frames_overflowed}, {"latency_ms_median", t.latency_ms_median},
                {"rmse_mm", t.rmse_mm}};
        if (!t.camera.empty()) j["camera"] = t.camera;
        if (!t.warning.empty()) j["warning"] = t.warning;
        if (!t.correction_refused.empty()) j["correction_refused"] = t.correction_refused;
        return j;
    }
    json operator()(const RoiSet& r) const {
        return {{"event", "roi_set"}, {"frame", frame_name(r.frame)}, {"region", region_to_json(r.region)}};
    }
    json operator()(const ToolPointsReceived& t) const {
        return {{"event", "tool_points"}, {"points", t.points}, {"message", "fitting against the next frame"}};
    }
    json operator()(const CommandApplied& c) const { return {{"event", "command"}, {"command", command_name(c.command)}}; }
    json operator()(const CorrectionApplied& c) const {
        return {{"event", "correction_applied"}, {"tool_points", c.tool_points}, {"paired", c.paired},
                {"median_before_mm", c.median_before_mm}, {"median_after_mm", c.median_after_mm},
                {"reduction", c.reduction}, {"translation_mm", vec3_to_json(c.translation_mm)},
                {"rotation_deg", c.rotation_deg}, {"range_offset_mm", c.range_offset_mm},
                {"incidence_mm", c.incidence_mm}};
    }
    json operator()(const CorrectionFailed& c) const { return {{"event", "correction_failed"}, {"message", c.message}}; }
    json operator()(const Registered& r) const {
        return {{"event", "registered"}, {"registration_ms", r.registration_ms}, {"frame_sequence", r.frame_sequence},
                {"rmse_mm", r.rmse_mm}};
    }
    json operator()(const StateChanged& s) const {
        return {{"event", "state"}, {"from", state_name(s.from)}, {"state", state_name(s.to)},
                {"reason", reason_name(s.reason)}, {"frame_sequence", s.frame_sequence}};
    }
    json operator()(const SessionError& e) const { return {{"event", "error"}, {"message", e.message}}; }
    json operator()(const SessionWarning& w) const { return {{"event", "warning"}, {"message", w.message}}; }
};

}  // namespace

const char* command_name(Command c) {
    switch (c) {
        case Command::register_now: return "register";
        case Command::reset: return "reset";
        case Command::pause: return "pause";
        case Command::resume: return "resume";
        case Command::snapshot: return "snapshot";
    }
    return "?";
}

std::string status_to_json(const StatusEvent& event) {
    return dump_json(std::visit(ToJson{}, event));
}

}  // namespace easyreg::session
