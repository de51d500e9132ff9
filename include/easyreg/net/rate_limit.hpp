#pragma once
// Bounds on what a peer can make the server do per second: wrong tokens per address, log
// lines per kind, TOOL_POINTS and commands per session. Callers pass the time, so the limits
// are tested without sleeping.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>

namespace easyreg::net {

using RateClock = std::chrono::steady_clock;

/// `capacity` actions at once, refilled at `per_second`.
class TokenBucket {
public:
    TokenBucket(double capacity, double per_second) : capacity_(capacity), rate_(per_second), tokens_(capacity) {}
    /// Takes one token if there is one.
    bool take(RateClock::time_point now);
    /// Seconds until a token is there (0 when one is).
    [[nodiscard]] double wait_s(RateClock::time_point now) const;

private:
    void refill(RateClock::time_point now) const;
    double capacity_, rate_;
    mutable double tokens_;
    mutable RateClock::time_point last_{};
    mutable bool started_ = false;
};

/// One bucket per peer address, at most `max_hosts` remembered: when full, the entries that
/// have refilled completely (they hold nothing against anyone) are forgotten first, then all.
class PerHostLimiter {
public:
    PerHostLimiter(double capacity, double per_second, std::size_t max_hosts = 4096)
        : capacity_(capacity), rate_(per_second), max_hosts_(max_hosts) {}
    /// False while `host` has used its budget (its next chance: wait_s).
    [[nodiscard]] bool allowed(const std::string& host, RateClock::time_point now) const;
    /// Charges one action (a wrong token) to `host`.
    void charge(const std::string& host, RateClock::time_point now);
    [[nodiscard]] double wait_s(const std::string& host, RateClock::time_point now) const;
    [[nodiscard]] std::size_t hosts() const { return buckets_.size(); }

private:
    double capacity_, rate_;
    std::size_t max_hosts_;
    std::unordered_map<std::string, TokenBucket> buckets_;
};

/// At most `per_second` log lines of one kind; the rest are counted and the count is told with
/// the next line let through ("… (N similar lines suppressed)").
class LogThrottle {
public:
    explicit LogThrottle(double per_second = 5, double burst = 10) : bucket_(burst, per_second) {}
    /// True when this line may be written; `suppressed` is then what was held back before it.
    bool admit(RateClock::time_point now, std::uint64_t& suppressed);

private:
    TokenBucket bucket_;
    std::uint64_t suppressed_ = 0;
};

}  // namespace easyreg::net
