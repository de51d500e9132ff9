#include <cmath>
#include <sstream>

#include "easyreg/net/server.hpp"

namespace easyreg::net {
namespace {

template <typename T>
std::optional<std::string> outside(const char* key, T value, T lo, T hi, const char* unit) {
    if constexpr (std::is_floating_point_v<T>) {
        if (std::isfinite(value) && value >= lo && value <= hi) return std::nullopt;
    } else {
        if (value >= lo && value <= hi) return std::nullopt;
    }
    std::ostringstream s;
    s << "server." << key << " must be " << lo << " to " << hi << unit << ", not " << value;
    return s.str();
}

}  // namespace

std::optional<std::string> server_config_problem(const ServerConfig& c) {
    for (auto p : {outside("hello_timeout_s", c.hello_timeout_s, 0.1, 60.0, " s"),
                   outside("idle_timeout_s", c.idle_timeout_s, 0.5, 3600.0, " s"),
                   outside("stall_timeout_s", c.stall_timeout_s, 0.1, 60.0, " s"),
                   outside("send_timeout_s", c.send_timeout_s, 0.05, 30.0, " s"),
                   outside("status_interval_s", c.status_interval_s, 0.05, 60.0, " s"),
                   outside<std::size_t>("queue_frames", c.queue_frames, 1, 1024, " frames"),
                   outside<std::size_t>("max_viewers", c.max_viewers, 0, 64, ""),
                   outside<std::size_t>("max_pending", c.max_pending, 1, 1024, " connections"),
                   outside("port", c.port, 0, 65535, "")})
        if (p) return p;
    return std::nullopt;
}

}  // namespace easyreg::net
