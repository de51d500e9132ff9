#pragma once
// The web view's picture of the session: a sink of the session core that keeps the newest
// frame, the rolling figures (latency, RMSE, fps) and the event log, for the HTTP threads.
#include <chrono>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "easyreg/session/sink.hpp"

namespace easyreg::view::detail {

class WebState : public session::SessionSink {
public:
    WebState();
    void on_event(const session::SessionEvent& event, std::uint64_t connection) override;
    void on_frame(const session::SessionFrame& frame) override;
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;

    /// The newest processed frame (shared, not copied), if any.
    [[nodiscard]] std::optional<session::SessionFrame> newest() const;
    /// `/api/state`: the current figures and every point and event with an id above `since`.
    [[nodiscard]] nlohmann::json state_json(std::uint64_t since) const;

private:
    double t_s() const;
    void push_fps(double now_s);

    mutable std::mutex mutex_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
    std::uint64_t next_id_ = 0;
    std::optional<session::SessionFrame> newest_;
    std::optional<double> registration_ms_;
    bool paused_ = false;
    double input_fps_ = 0, processed_fps_ = 0;
    std::uint64_t received_in_second_ = 0, processed_in_second_ = 0;
    double second_started_s_ = 0;
    std::deque<nlohmann::json> points_, fps_, events_;
};

}  // namespace easyreg::view::detail
