#pragma once
// The headset's side of the protocol over a real socket: what `easyreg simulate --connect`
// and the tests use to play a HoloLens 2.
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "easyreg/net/protocol.hpp"

namespace easyreg::net {

class Client {
public:
    /// Connects; throws std::runtime_error naming the address when it cannot.
    Client(const std::string& host, int port, std::chrono::milliseconds timeout = std::chrono::seconds(5));
    ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;

    /// Sends one message; false when the connection is gone (or the send stalled 2 s).
    bool send(const Message& message);
    /// Raw bytes, for tests that send what no encoder would.
    bool send_bytes(const std::vector<std::uint8_t>& bytes);
    /// The next message, waiting up to `timeout`; nullopt on timeout. Throws ProtocolError
    /// for a malformed server stream and std::runtime_error("connection closed") at EOF.
    [[nodiscard]] std::optional<Message> receive(std::chrono::milliseconds timeout);
    /// True once the server has closed the connection (seen by receive).
    [[nodiscard]] bool closed() const { return closed_; }
    void close();

private:
    int fd_ = -1;
    std::uint32_t sequence_ = 0;
    StreamDecoder decoder_;
    bool closed_ = false;
};

/// Convenience: HELLO, then wait for WELCOME. Throws std::runtime_error with the server's
/// ERROR text when it refuses.
Welcome say_hello(Client& client, const Hello& hello, std::chrono::milliseconds timeout = std::chrono::seconds(10));

}  // namespace easyreg::net
