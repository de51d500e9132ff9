#include "web_state.hpp"

#include <chrono>

#include "easyreg/session/status.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::view::detail {
namespace {

constexpr std::size_t kMaxPoints = 3000;  // about a minute at 45 Hz
constexpr std::size_t kMaxEvents = 300;
constexpr std::size_t kMaxFps = 120;

template <typename T>
void push_bounded(std::deque<T>& d, T item, std::size_t cap) {
    d.push_back(std::move(item));
    while (d.size() > cap) d.pop_front();
}

nlohmann::json nullable(bool has, double value) { return has ? nlohmann::json(value) : nlohmann::json(nullptr); }

std::int64_t wall_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

WebState::WebState() = default;

double WebState::t_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

void WebState::on_event(const session::SessionEvent& event, std::uint64_t) {
    if (!std::holds_alternative<session::SessionStart>(event)) return;
    std::lock_guard lock(mutex_);
    paused_ = false;  // a new session starts unpaused
    registration_ms_.reset();
}

void WebState::push_fps(double now_s) {
    // Counted here rather than from the 1 Hz STATUS, which a replay (not live) does not send.
    const double dt = now_s - second_started_s_;
    if (dt < 1.0) return;
    if (dt > 3.0) {  // the first frame after a pause in the stream: count from it
        received_in_second_ = processed_in_second_ = 0;
        second_started_s_ = now_s;
        return;
    }
    input_fps_ = static_cast<double>(received_in_second_) / dt;
    processed_fps_ = static_cast<double>(processed_in_second_) / dt;
    push_bounded(fps_, nlohmann::json{{"id", ++next_id_}, {"t_s", now_s}, {"input_fps", input_fps_}, {"processed_fps", processed_fps_}},
                 kMaxFps);
    received_in_second_ = processed_in_second_ = 0;
    second_started_s_ = now_s;
}

void WebState::on_frame(const session::SessionFrame& f) {
    std::lock_guard lock(mutex_);
    const double now = t_s();
    ++received_in_second_;
    if (f.result) {
        ++processed_in_second_;
        newest_ = f;
        const FrameResult& r = *f.result;
        // Registration and catch-up frames wait by design; their latency is not tracking's.
        const bool tracking_latency = !r.registered && !f.catch_up;
        push_bounded(points_,
                     nlohmann::json{{"id", ++next_id_}, {"t_s", now}, {"latency_ms", nullable(tracking_latency, f.latency_ms)},
                                    {"rmse_mm", nullable(r.pose_valid, r.rmse_mm)}, {"state", state_name(r.state)}},
                     kMaxPoints);
        if (r.registered && r.pose_valid) registration_ms_ = r.registration_ms;
    }
    push_fps(now);
}

void WebState::on_status(const session::StatusEvent& status, std::uint64_t) {
    if (std::holds_alternative<session::StatusTick>(status)) return;  // the figures come from frames
    std::lock_guard lock(mutex_);
    if (const auto* c = std::get_if<session::CommandApplied>(&status)) {
        if (c->command == session::Command::pause) paused_ = true;
        if (c->command == session::Command::resume) paused_ = false;
    }
    push_bounded(events_,
                 nlohmann::json{{"id", ++next_id_}, {"t_s", t_s()}, {"wall_ms", wall_ms()},
                                {"event", parse_json(session::status_to_json(status), "status event")}},
                 kMaxEvents);
}

std::optional<session::SessionFrame> WebState::newest() const {
    std::lock_guard lock(mutex_);
    return newest_;
}

nlohmann::json WebState::state_json(std::uint64_t since) const {
    std::lock_guard lock(mutex_);
    nlohmann::json j = {{"next", next_id_}, {"paused", paused_}, {"input_fps", input_fps_}, {"processed_fps", processed_fps_},
                        {"registration_ms", registration_ms_ ? nlohmann::json(*registration_ms_) : nlohmann::json(nullptr)}};
    if (newest_ && newest_->result) {
        const FrameResult& r = *newest_->result;
        j["state"] = state_name(r.state);
        j["reason"] = reason_name(r.reason);
        j["frame_sequence"] = r.frame_sequence;
        j["rmse_mm"] = r.rmse_mm;
        j["inlier_fraction"] = r.inlier_fraction;
        j["latency_ms"] = newest_->latency_ms;
    } else {
        j["state"] = "SEARCHING";
        j["reason"] = "none";
        j["frame_sequence"] = nullptr;
    }
    for (const char* key : {"points", "fps", "events"}) j[key] = nlohmann::json::array();
    auto newer = [&](const std::deque<nlohmann::json>& d, const char* key) {
        for (const auto& item : d)
            if (item["id"].get<std::uint64_t>() > since) j[key].push_back(item);
    };
    newer(points_, "points");
    newer(fps_, "fps");
    newer(events_, "events");
    return j;
}

}  // namespace easyreg::view::detail
