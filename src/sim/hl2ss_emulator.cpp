#include "easyreg/sim/hl2ss_emulator.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "easyreg/core/ticks.hpp"
#include "easyreg/net/hl2ss_wire.hpp"

namespace easyreg::sim {
namespace {

using Clock = std::chrono::steady_clock;

/// Reads exactly n bytes within 5 s; false otherwise.
bool read_exact(int fd, std::uint8_t* out, std::size_t n) {
    std::size_t got = 0;
    const auto deadline = Clock::now() + std::chrono::seconds(5);
    while (got < n && Clock::now() < deadline) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) continue;
        const ssize_t k = ::recv(fd, out + got, n - got, 0);
        if (k == 0) return false;
        if (k < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
            return false;
        }
        got += static_cast<std::size_t>(k);
    }
    return got == n;
}

}  // namespace

Hl2ssEmulator::Hl2ssEmulator(const Simulator& simulator, const CameraModel& camera, Hl2ssEmulatorOptions options)
    : simulator_(simulator), camera_(camera), options_(std::move(options)) {
    for (int k = 0; k < simulator_.scenario().frames; ++k) frames_.push_back(simulator_.render(k).frame);
    listener_ = net::detail::listen_tcp(options_.bind, options_.port, 4);
}

Hl2ssEmulator::~Hl2ssEmulator() { stop(); }

int Hl2ssEmulator::port() const { return net::detail::local_port(listener_.get()); }

void Hl2ssEmulator::start_in_background(int max_clients) {
    thread_ = std::thread([this, max_clients] { serve(max_clients); });
}

void Hl2ssEmulator::stop() {
    stopping_ = true;
    if (thread_.joinable()) thread_.join();
}

void Hl2ssEmulator::serve(int max_clients) {
    // One client at a time, as hl2ss: the next connection waits in the backlog until this one ends.
    for (int served = 0; !stopping_ && (max_clients < 0 || served < max_clients);) {
        pollfd p{listener_.get(), POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) continue;
        // Non-blocking, so a client that stops reading times the stream out instead of hanging it.
        net::detail::Fd client(::accept4(listener_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
        if (!client.valid()) continue;
        net::detail::set_nodelay(client.get());
        serve_client(client.get());
        ++served;
    }
}

void Hl2ssEmulator::serve_client(int fd) {
    std::uint8_t mode = 0;
    if (!read_exact(fd, &mode, 1)) return;
    if ((mode & 3) == 2) {  // calibration, then the server returns
        const auto reply = hl2ss::calibration_reply(camera_, simulator_.scenario().T_rig_camera);
        (void)net::detail::send_all(fd, reply.data(), reply.size(), std::chrono::seconds(5));
        return;
    }
    // The rest of the configuration, checked as hl2ss's server does: any bad field closes.
    std::array<std::uint8_t, 9> rest{};
    if (!read_exact(fd, rest.data(), rest.size())) return;
    const std::uint8_t divisor = rest[0], profile_z = rest[1], profile_ab = rest[2];
    std::uint32_t bitrate = 0;
    std::memcpy(&bitrate, rest.data() + 4, 4);
    std::vector<std::uint8_t> options(16u * rest[8]);
    if (!read_exact(fd, options.data(), options.size())) return;
    const bool valid_ab = profile_ab <= 3 || profile_ab == 255;
    if (divisor < 1 || profile_z > 1 || !valid_ab || bitrate == 0) return;
    if (profile_z != 0 || profile_ab != 255) return;  // the emulator streams the lossless profile only
    if ((mode & 3) == 3) return;
    ++streams_;
    const bool with_pose = (mode & 3) == 1;
    const double period_s = divisor / simulator_.scenario().fps;
    const auto t0 = Clock::now();
    std::size_t sent = 0;
    for (int r = 0; r < options_.repeat && !stopping_; ++r)
        for (std::size_t k = 0; k < frames_.size() && !stopping_; k += divisor) {
            if (options_.realtime)
                std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(period_s * static_cast<double>(sent))));
            // The headset's clock runs on across repeats and reconnects, as a real one does.
            Frame f = frames_[k];
            f.host_ticks += static_cast<std::int64_t>(r + replays_) * seconds_to_ticks(frames_.size() / simulator_.scenario().fps);
            const auto bytes = hl2ss::packet_bytes(f, static_cast<std::uint64_t>(static_cast<double>(f.host_ticks) * 6.2976),
                                                   with_pose);
            if (!net::detail::send_all(fd, bytes.data(), bytes.size(), std::chrono::seconds(5))) {
                replays_ += r + 1;
                return;
            }
            ++sent;
        }
    replays_ += options_.repeat;
}

net::Hl2ssCounts play_through_hl2ss(const Simulator& simulator, const CameraModel& camera, session::SessionCore& core,
                                    int divisor, const std::filesystem::path& calibration_dir,
                                    std::function<void(int, const std::string&)> log) {
    Hl2ssEmulatorOptions eo;
    eo.port = 0;
    Hl2ssEmulator emulator(simulator, camera, eo);
    emulator.start_in_background();
    net::Hl2ssParams p;
    p.host = "127.0.0.1";
    p.port = emulator.port();
    p.divisor = divisor;
    p.calibration_dir = calibration_dir;
    net::Hl2ssSource source(p, std::move(log));
    source.start();
    std::thread processing([&] { core.run(source); });
    const auto expected = static_cast<std::uint64_t>((simulator.scenario().frames + divisor - 1) / divisor);
    const auto deadline = Clock::now() + std::chrono::seconds(60) +
                          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                              static_cast<double>(simulator.scenario().frames) / simulator.scenario().fps));
    while (source.counts().packets < expected && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last frames' processing
    source.stop();
    processing.join();
    emulator.stop();
    return source.counts();
}

}  // namespace easyreg::sim
