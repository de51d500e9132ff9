#include "easyreg/net/hl2ss_source.hpp"

#include "easyreg/core/camera_check.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <utility>

#include "easyreg/core/errors.hpp"
#include "easyreg/net/hl2ss_wire.hpp"
#include "easyreg/net/socket.hpp"

namespace easyreg::net {
namespace {

using detail::Fd;
using Clock = std::chrono::steady_clock;

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long>(s * 1000)); }

/// What a stream problem means for the user.
struct StreamError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Reads exactly `n` bytes within `timeout` of progress; false when the peer closed first.
bool recv_exact(int fd, std::uint8_t* out, std::size_t n, std::chrono::milliseconds timeout, const std::atomic<bool>& stop) {
    std::size_t got = 0;
    while (got < n) {
        if (stop) return false;
        pollfd p{fd, POLLIN, 0};
        const int r = ::poll(&p, 1, std::min<int>(200, static_cast<int>(timeout.count())));
        if (r == 0) {
            timeout -= std::chrono::milliseconds(200);
            if (timeout.count() <= 0)
                throw StreamError("the headset stopped sending in the middle of a packet (" + std::to_string(got) + " of " +
                                  std::to_string(n) + " bytes)");
            continue;
        }
        const ssize_t k = ::recv(fd, out + got, n - got, 0);
        if (k == 0 || (k < 0 && errno == ECONNRESET)) return false;  // closed (a reset is a close with our bytes unread)
        if (k < 0) {
            if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
            throw StreamError(std::string("reading failed: ") + std::strerror(errno));
        }
        got += static_cast<std::size_t>(k);
    }
    return true;
}

std::string where(const Hl2ssParams& p) { return p.host + ":" + std::to_string(p.port); }

}  // namespace

Hl2ssSource::Hl2ssSource(Hl2ssParams params, std::function<void(int, const std::string&)> log)
    : params_(std::move(params)), log_(std::move(log)) {
    if (params_.divisor < 1 || params_.divisor > 255) throw std::invalid_argument("--hl2ss-divisor must be 1..255");
    if (params_.calibration_dir.empty()) params_.calibration_dir = "hl2ss-calibration-" + params_.host;
}

Hl2ssSource::~Hl2ssSource() { stop(); }

void Hl2ssSource::start() {
    const auto dir = params_.calibration_dir;
    if (std::filesystem::exists(dir / "rm_depth_ahat" / "uv2xy.bin") || std::filesystem::exists(dir / "uv2xy.bin")) {
        calibration_ = hl2ss::load_calibration(dir);
        log_(0, "hl2ss calibration from " + dir.string());
    } else {
        // Mode 2: one byte out, the whole reply back, then the headset closes.
        Fd fd = detail::connect_tcp(params_.host, params_.port, ms(params_.connect_timeout_s));
        const std::uint8_t mode2 = 2;
        if (!detail::send_all(fd.get(), &mode2, 1, ms(params_.connect_timeout_s)))
            throw std::runtime_error(where(params_) + ": cannot ask for the calibration");
        std::vector<std::uint8_t> reply(hl2ss::kCalibrationBytes);
        std::atomic<bool> never{false};
        try {
            if (!recv_exact(fd.get(), reply.data(), reply.size(), ms(params_.read_timeout_s * 4), never))
                throw std::runtime_error(where(params_) + " closed before sending the calibration: not hl2ss's AHAT port "
                                                          "(3804), or another client holds it");
        } catch (const StreamError& e) {
            throw std::runtime_error(where(params_) + ": calibration: " + e.what());
        }
        calibration_ = hl2ss::save_and_load_calibration(reply, dir);
        log_(0, "hl2ss calibration fetched from " + where(params_) + ", cached in " + dir.string());
    }
    // A calibration that maps no usable ray (NaN, degenerate) would never register and name
    // nothing: refused here, as a HELLO camera is (bad_camera).
    if (auto problem = camera_usability_problem(*calibration_.camera))
        throw InputError(dir.string() + ": the hl2ss calibration's camera is unusable: " + *problem);
    thread_ = std::thread([this] { stream_loop(); });
}

void Hl2ssSource::stop() {
    stopping_ = true;
    if (const int fd = socket_.load(); fd >= 0) ::shutdown(fd, SHUT_RDWR);
    if (thread_.joinable()) thread_.join();
    {
        std::lock_guard lock(mutex_);
        ended_ = true;
    }
    cv_.notify_all();
}

Hl2ssCounts Hl2ssSource::counts() const {
    std::lock_guard lock(mutex_);
    return counts_;
}

void Hl2ssSource::push(hl2ss::AhatPacket&& packet) {
    {
        std::lock_guard lock(mutex_);
        ++counts_.packets;
        counts_.without_pose += !packet.frame.T_world_rig.has_value();
        if (queued_frames_ >= params_.queue_frames) {
            // Processing stalled longer than the queue holds: the oldest goes (counted).
            for (auto it = queue_.begin(); it != queue_.end(); ++it)
                if (std::holds_alternative<session::SourceFrame>(*it)) {
                    queue_.erase(it);
                    --queued_frames_;
                    ++counts_.overflowed;
                    ++overflowed_since_take_;
                    break;
                }
        }
        session::SourceFrame f;
        f.frame = std::move(packet.frame);
        // hl2ss packets carry no frame counter: ours counts on across reconnects, so POSEs,
        // recordings and reports can tell frames apart.
        f.frame.sequence = counts_.packets - 1;
        f.connection = 1;
        queue_.emplace_back(std::move(f));
        ++queued_frames_;
    }
    cv_.notify_one();
}

bool Hl2ssSource::stream_once() {
    Fd fd = detail::connect_tcp(params_.host, params_.port, ms(params_.connect_timeout_s));
    socket_ = fd.get();
    struct Clear {
        std::atomic<int>& s;
        ~Clear() { s = -1; }
    } clear{socket_};
    const auto cfg = hl2ss::config_bytes(hl2ss::lossless_config(params_.divisor));
    if (!detail::send_all(fd.get(), cfg.data(), cfg.size(), ms(params_.connect_timeout_s)))
        throw StreamError("the headset closed the stream at once, before taking the configuration: another client holds "
                          "hl2ss's port (one client per port), or the app is stopping");
    {
        std::lock_guard lock(mutex_);
        ++counts_.connections;
    }
    log_(0, "hl2ss: streaming AHAT from " + where(params_) + " (lossless, divisor " + std::to_string(params_.divisor) + ", " +
                std::to_string(45.0 / params_.divisor).substr(0, 4) + " fps at most)");
    std::vector<std::uint8_t> payload(hl2ss::kLosslessPayloadBytes);
    std::array<float, 16> pose{};
    std::uint64_t packets = 0;
    while (!stopping_) {
        std::array<std::uint8_t, 12> head{};
        if (!recv_exact(fd.get(), head.data(), head.size(), ms(params_.read_timeout_s), stopping_)) {
            if (stopping_) return false;
            throw StreamError(packets == 0 ? "the headset closed the stream at once: another client holds hl2ss's port (one "
                                             "client per port), or the app is stopping"
                                           : "the headset closed the stream");
        }
        std::uint64_t timestamp = 0;
        std::uint32_t size = 0;
        std::memcpy(&timestamp, head.data(), 8);
        std::memcpy(&size, head.data() + 8, 4);
        if (size != hl2ss::kLosslessPayloadBytes)  // checked before reading (or allocating) anything more
            throw StreamError("a packet of " + std::to_string(size) + " payload bytes where a lossless 512x512 AHAT packet has " +
                              std::to_string(hl2ss::kLosslessPayloadBytes) +
                              ": not hl2ss's AHAT port (Long Throw is 3805, 320x288), or not hl2ss at all");
        if (!recv_exact(fd.get(), payload.data(), payload.size(), ms(params_.read_timeout_s), stopping_) ||
            !recv_exact(fd.get(), reinterpret_cast<std::uint8_t*>(pose.data()), sizeof pose, ms(params_.read_timeout_s),
                        stopping_)) {
            if (stopping_) return false;
            throw StreamError("the headset closed the stream in the middle of a packet");
        }
        try {
            push(hl2ss::decode_ahat_packet(timestamp, payload.data(), payload.size(), pose.data(), where(params_)));
        } catch (const InputError& e) {
            throw StreamError(e.what());
        }
        ++packets;
    }
    return false;
}

void Hl2ssSource::stream_loop() {
    {
        std::lock_guard lock(mutex_);
        // The device's own table and camera-on-rig transform, once: a reconnect continues the
        // same session (the world frame is the app's, which survives a dropped link).
        queue_.emplace_back(session::SourceEvent{session::SessionStart{calibration_.camera, calibration_.T_rig_camera, "headset", ""}, 1});
    }
    double backoff_s = 0.5;
    while (!stopping_) {
        const auto t0 = Clock::now();
        try {
            if (!stream_once()) break;
        } catch (const std::exception& e) {
            if (stopping_) break;
            log_(1, "hl2ss " + where(params_) + ": " + e.what());
        }
        if (stopping_) break;
        // A connection that streamed for a while resets the back-off; one that failed at once doubles it.
        backoff_s = std::chrono::duration<double>(Clock::now() - t0).count() > 5.0 ? 0.5
                                                                                    : std::min(params_.max_backoff_s, backoff_s * 2);
        log_(1, "hl2ss: reconnecting to " + where(params_) + " in " + std::to_string(backoff_s).substr(0, 4) + " s");
        {
            std::lock_guard lock(mutex_);
            ++counts_.reconnects;
        }
        for (double waited = 0; waited < backoff_s && !stopping_; waited += 0.05)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
}

session::SourceBatch Hl2ssSource::take(std::chrono::milliseconds timeout) {
    session::SourceBatch b;
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return !queue_.empty() || ended_; });
    b.items.swap(queue_);
    queued_frames_ = 0;
    b.overflowed = std::exchange(overflowed_since_take_, 0);
    b.ended = ended_ && b.items.empty();
    b.draining = stopping_;
    return b;
}

}  // namespace easyreg::net
