#include "easyreg/net/client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>

#include "easyreg/net/socket.hpp"

namespace easyreg::net {

Client::Client(const std::string& host, int port, std::chrono::milliseconds timeout)
    : fd_(detail::connect_tcp(host, port, timeout).release()) {}

Client::~Client() { close(); }

void Client::close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

bool Client::send_bytes(const std::vector<std::uint8_t>& bytes) {
    if (fd_ < 0) return false;
    return detail::send_all(fd_, bytes.data(), bytes.size(), std::chrono::seconds(2));
}

bool Client::send(const Message& message) { return send_bytes(encode(message, sequence_++)); }

std::optional<Message> Client::receive(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::uint8_t buf[65536];
    while (true) {
        if (auto m = decoder_.next()) return m;
        if (closed_ || fd_ < 0) throw std::runtime_error("connection closed");
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return std::nullopt;
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left.count())) != 1) return std::nullopt;
        const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
        if (n > 0) {
            decoder_.feed(buf, static_cast<std::size_t>(n));
        } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
            closed_ = true;
        }
    }
}

Welcome say_hello(Client& client, const Hello& hello, std::chrono::milliseconds timeout) {
    if (!client.send(hello)) throw std::runtime_error("cannot send HELLO");
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        const auto m = client.receive(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
        if (!m) break;
        if (const auto* w = std::get_if<Welcome>(&*m)) return *w;
        if (const auto* e = std::get_if<ErrorMessage>(&*m))
            throw std::runtime_error(std::string("server refused: ") + error_code_name(e->code) + ": " + e->text);
    }
    throw std::runtime_error("no WELCOME from the server");
}

}  // namespace easyreg::net
