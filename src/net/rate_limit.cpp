#include "easyreg/net/rate_limit.hpp"

#include <algorithm>
#include <utility>

namespace easyreg::net {

void TokenBucket::refill(RateClock::time_point now) const {
    if (!started_) {
        started_ = true;
        last_ = now;
        return;
    }
    const double dt = std::chrono::duration<double>(now - last_).count();
    if (dt > 0) tokens_ = std::min(capacity_, tokens_ + dt * rate_);
    last_ = std::max(last_, now);
}

bool TokenBucket::take(RateClock::time_point now) {
    refill(now);
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
}

double TokenBucket::wait_s(RateClock::time_point now) const {
    refill(now);
    return tokens_ >= 1.0 ? 0.0 : (1.0 - tokens_) / rate_;
}

bool PerHostLimiter::allowed(const std::string& host, RateClock::time_point now) const { return wait_s(host, now) == 0.0; }

double PerHostLimiter::wait_s(const std::string& host, RateClock::time_point now) const {
    const auto it = buckets_.find(host);
    return it == buckets_.end() ? 0.0 : it->second.wait_s(now);
}

void PerHostLimiter::charge(const std::string& host, RateClock::time_point now) {
    auto it = buckets_.find(host);
    if (it == buckets_.end()) {
        if (buckets_.size() >= max_hosts_) {
            // Full buckets cost nothing to forget; if every address is still paying, start over
            // rather than grow (a spray of addresses must not grow memory).
            std::erase_if(buckets_, [&](const auto& kv) { return kv.second.wait_s(now) == 0.0; });
            if (buckets_.size() >= max_hosts_) buckets_.clear();
        }
        it = buckets_.emplace(host, TokenBucket(capacity_, rate_)).first;
    }
    (void)it->second.take(now);
}

bool LogThrottle::admit(RateClock::time_point now, std::uint64_t& suppressed) {
    if (!bucket_.take(now)) {
        ++suppressed_;
        return false;
    }
    suppressed = std::exchange(suppressed_, 0);
    return true;
}

}  // namespace easyreg::net
