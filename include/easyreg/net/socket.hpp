#pragma once
// Thin POSIX socket helpers (IPv4 TCP) for the servers (headset, OpenIGTLink) and the client.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace easyreg::net::detail {

/// An owned file descriptor, closed on destruction.
class Fd {
public:
    Fd() = default;
    explicit Fd(int fd) : fd_(fd) {}
    ~Fd() { reset(); }
    Fd(Fd&& o) noexcept : fd_(o.release()) {}
    Fd& operator=(Fd&& o) noexcept {
        if (this != &o) reset(o.release());
        return *this;
    }
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    [[nodiscard]] int get() const { return fd_; }
    [[nodiscard]] bool valid() const { return fd_ >= 0; }
    int release() {
        const int f = fd_;
        fd_ = -1;
        return f;
    }
    void reset(int fd = -1);

private:
    int fd_ = -1;
};

/// Listening socket on `address:port` (port 0: any free port). Throws std::runtime_error
/// naming the address and the system's reason.
Fd listen_tcp(const std::string& address, int port, int backlog = 64);  ///< IPv4 or IPv6
[[nodiscard]] int local_port(int fd);
/// Connects (blocking, with a timeout). Throws std::runtime_error.
Fd connect_tcp(const std::string& host, int port, std::chrono::milliseconds timeout);
void set_nonblocking(int fd);
/// "address:port" of the connected peer.
[[nodiscard]] std::string peer_name(int fd);  ///< "1.2.3.4:5678" or "[::1]:5678"
/// The address part of a peer_name ("1.2.3.4", "[::1]"): what per-address limits count by.
[[nodiscard]] std::string peer_host(const std::string& peer);
void set_nodelay(int fd);
/// True when `address` is a loopback address (127.0.0.0/8, ::1 or "localhost").
[[nodiscard]] bool is_loopback(const std::string& address);
/// Sends every byte or fails: false on error or when `timeout` passes without progress.
[[nodiscard]] bool send_all(int fd, const std::uint8_t* data, std::size_t size, std::chrono::milliseconds timeout);
/// Equal-length-independent constant-time comparison (no early exit on the first mismatch).
[[nodiscard]] bool constant_time_equal(const std::string& a, const std::string& b);

}  // namespace easyreg::net::detail
