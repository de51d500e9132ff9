#pragma once
// `serve`'s log: one line per status event (the 1 Hz status line, state changes,
// registrations, corrections, errors), through spdlog. Client-supplied text is escaped so a
// client cannot forge log lines.
#include "easyreg/session/sink.hpp"

namespace easyreg::net {

class LogSink : public session::SessionSink {
public:
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;
};

}  // namespace easyreg::net
