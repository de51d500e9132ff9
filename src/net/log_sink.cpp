#include "easyreg/net/log_sink.hpp"

#include <spdlog/spdlog.h>

namespace easyreg::net {

void LogSink::on_status(const session::StatusEvent& status, std::uint64_t connection) {
    if (const auto* t = std::get_if<session::StatusTick>(&status)) {
        spdlog::info("{:<9} in {:5.1f} fps  processed {:5.1f} fps  latency {:5.1f} ms  RMSE {:.2f} mm  dropped {}",
                     state_name(t->state), t->input_fps, t->processed_fps, t->latency_ms_median, t->rmse_mm,
                     t->frames_dropped + t->frames_overflowed);
        return;
    }
    // status_to_json escapes control characters, so a message cannot start a new log line.
    const std::string text = session::status_to_json(status);
    if (std::holds_alternative<session::SessionError>(status)) spdlog::error("session {}: {}", connection, text);
    else if (std::holds_alternative<session::SessionWarning>(status)) spdlog::warn("session {}: {}", connection, text);
    else spdlog::info("session {}: {}", connection, text);
}

}  // namespace easyreg::net
