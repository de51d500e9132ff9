#pragma once
// The viewers' result sink: every processed frame's POSE and every STATUS of the session, to
// every display-only connection, whichever source the frames came from (docs/protocol.md,
// "Viewers"). Its own thread and queue: a slow viewer never holds up tracking or the headset.
#include <functional>

#include "easyreg/net/protocol.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::net {

class ViewerSink : public session::SessionSink {
public:
    explicit ViewerSink(std::function<void(const Message&)> broadcast) : broadcast_(std::move(broadcast)) {}
    void on_frame(const session::SessionFrame& frame) override;
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;

private:
    std::function<void(const Message&)> broadcast_;
};

}  // namespace easyreg::net
