#pragma once
// The headset's result sink: a POSE per processed frame and a STATUS per status event, sent to
// the connection the frame or event came from (docs/protocol.md). Sending runs on the sink's
// own thread, so a headset that reads slowly never holds up tracking.
#include <functional>

#include "easyreg/net/protocol.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::net {

/// The POSE message for one processed frame; latency is received → now.
[[nodiscard]] PoseMessage pose_message(const session::SessionFrame& frame);

class HeadsetSink : public session::SessionSink {
public:
    /// `send(connection, message)`: the server's sender; a closed connection ignores it.
    explicit HeadsetSink(std::function<void(std::uint64_t, const Message&)> send) : send_(std::move(send)) {}
    void on_frame(const session::SessionFrame& frame) override;
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;

private:
    std::function<void(std::uint64_t, const Message&)> send_;
};

}  // namespace easyreg::net
