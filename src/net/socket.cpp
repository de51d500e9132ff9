#include "easyreg/net/socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace easyreg::net::detail {

void Fd::reset(int fd) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
}

namespace {

/// IPv4 or IPv6: a literal address, "localhost" (127.0.0.1) or a host name (its first address).
struct Address {
    sockaddr_storage storage{};
    socklen_t length = 0;
    [[nodiscard]] const sockaddr* get() const { return reinterpret_cast<const sockaddr*>(&storage); }
    [[nodiscard]] int family() const { return storage.ss_family; }
};

Address resolve(const std::string& host, int port) {
    const std::string h = host == "localhost" ? "127.0.0.1" : host;
    // "[::1]" as written in URLs is accepted too.
    const std::string bare = h.size() > 2 && h.front() == '[' && h.back() == ']' ? h.substr(1, h.size() - 2) : h;
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* res = nullptr;
    const std::string service = std::to_string(port);
    if (::getaddrinfo(bare.c_str(), service.c_str(), &hints, &res) != 0 || res == nullptr)
        throw std::runtime_error("cannot resolve address '" + host + "'");
    Address a;
    std::memcpy(&a.storage, res->ai_addr, res->ai_addrlen);
    a.length = res->ai_addrlen;
    ::freeaddrinfo(res);
    return a;
}

std::string sys_error() { return std::strerror(errno); }

}  // namespace

Fd listen_tcp(const std::string& address, int port, int backlog) {
    const Address sa = resolve(address, port);
    Fd fd(::socket(sa.family(), SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd.valid()) throw std::runtime_error("socket: " + sys_error());
    const int one = 1;
    ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (sa.family() == AF_INET6) ::setsockopt(fd.get(), IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one);
    if (::bind(fd.get(), sa.get(), sa.length) != 0)
        throw std::runtime_error("cannot listen on " + address + ":" + std::to_string(port) + ": " + sys_error());
    if (::listen(fd.get(), backlog) != 0) throw std::runtime_error("listen: " + sys_error());
    set_nonblocking(fd.get());
    return fd;
}

int local_port(int fd) {
    sockaddr_storage sa{};
    socklen_t n = sizeof sa;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &n) != 0) return -1;
    if (sa.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&sa)->sin6_port);
    return ntohs(reinterpret_cast<const sockaddr_in*>(&sa)->sin_port);
}

Fd connect_tcp(const std::string& host, int port, std::chrono::milliseconds timeout) {
    const Address sa = resolve(host, port);
    Fd fd(::socket(sa.family(), SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd.valid()) throw std::runtime_error("socket: " + sys_error());
    set_nonblocking(fd.get());
    const std::string where = host + ":" + std::to_string(port);
    if (::connect(fd.get(), sa.get(), sa.length) != 0) {
        if (errno != EINPROGRESS) throw std::runtime_error("cannot connect to " + where + ": " + sys_error());
        pollfd p{fd.get(), POLLOUT, 0};
        if (::poll(&p, 1, static_cast<int>(timeout.count())) != 1)
            throw std::runtime_error("cannot connect to " + where + ": timed out");
        int err = 0;
        socklen_t len = sizeof err;
        ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &len);
        if (err != 0) throw std::runtime_error("cannot connect to " + where + ": " + std::strerror(err));
    }
    set_nodelay(fd.get());
    return fd;
}

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL, 0) | O_NONBLOCK); }

std::string peer_name(int fd) {
    sockaddr_storage sa{};
    socklen_t n = sizeof sa;
    if (::getpeername(fd, reinterpret_cast<sockaddr*>(&sa), &n) != 0) return "?";
    char buf[INET6_ADDRSTRLEN] = {};
    if (sa.ss_family == AF_INET6) {
        const auto* a6 = reinterpret_cast<const sockaddr_in6*>(&sa);
        ::inet_ntop(AF_INET6, &a6->sin6_addr, buf, sizeof buf);
        return "[" + std::string(buf) + "]:" + std::to_string(ntohs(a6->sin6_port));
    }
    const auto* a4 = reinterpret_cast<const sockaddr_in*>(&sa);
    ::inet_ntop(AF_INET, &a4->sin_addr, buf, sizeof buf);
    return std::string(buf) + ":" + std::to_string(ntohs(a4->sin_port));
}

std::string peer_host(const std::string& peer) {
    const auto colon = peer.rfind(':');
    return colon == std::string::npos ? peer : peer.substr(0, colon);
}

void set_nodelay(int fd) {
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

bool is_loopback(const std::string& address) {
    if (address == "localhost") return true;
    const std::string bare = address.size() > 2 && address.front() == '[' && address.back() == ']'
                                 ? address.substr(1, address.size() - 2) : address;
    in_addr a{};
    if (::inet_pton(AF_INET, bare.c_str(), &a) == 1) return (ntohl(a.s_addr) >> 24) == 127;
    in6_addr a6{};
    if (::inet_pton(AF_INET6, bare.c_str(), &a6) == 1) return IN6_IS_ADDR_LOOPBACK(&a6);
    return false;
}

bool send_all(int fd, const std::uint8_t* data, std::size_t size, std::chrono::milliseconds timeout) {
    std::size_t sent = 0;
    while (sent < size) {
        const ssize_t n = ::send(fd, data + sent, size - sent, MSG_NOSIGNAL);
        if (n > 0) {
            sent += static_cast<std::size_t>(n);
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            pollfd p{fd, POLLOUT, 0};
            if (::poll(&p, 1, static_cast<int>(timeout.count())) != 1) return false;
            if (p.revents & (POLLERR | POLLHUP)) return false;
            continue;
        }
        return false;
    }
    return true;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
    // Every byte of the longer string is visited whatever the contents, so the time says
    // nothing about where the first difference is.
    const std::size_t n = std::max(a.size(), b.size());
    unsigned diff = static_cast<unsigned>(a.size() ^ b.size());
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
        const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
        diff |= static_cast<unsigned>(x ^ y);
    }
    return diff == 0;
}

}  // namespace easyreg::net::detail
