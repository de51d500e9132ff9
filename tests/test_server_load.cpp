// The load test: a real session streams 45 Hz frames over loopback while unauthenticated
// peers attack the server — wrong tokens with costly camera blocks, connections that never say
// HELLO, garbage, a HELLO trickled a byte at a time. The session's POSE count and latency
// (median, p99) must stay within noise of a quiet run of the same frames. Figures from
// several runs are in docs/benchmarks.md ("The server under attack").
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <thread>

#include "easyreg/net/socket.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "server_harness.hpp"

namespace easyreg::net {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr const char* kToken = "the real headset's token";

struct Figures {
    int answered = 0;
    double median_ms = 0, p99_ms = 0;
};

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

/// Plays the static demo scene (classic sensor: the transport is measured, not the sensor).
Figures play_session(Harness& h) {
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.sensor = sim::sensor_preset("classic");
    sc.frames = 270;  // 6 s at 45 Hz
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    SimulatedHeadsetOptions o;
    o.port = h.server->port();
    o.token = kToken;
    o.linger_s = 1.0;
    const SimulatedSession s = run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
    for (const auto& e : s.errors) ADD_FAILURE() << "the real headset got ERROR " << error_code_name(e.code) << ": " << e.text;
    Figures f;
    std::vector<double> latency;
    for (const auto& fr : s.frames) {
        f.answered += fr.answered;
        if (fr.answered && !fr.registered && !fr.catch_up) latency.push_back(fr.server_latency_ms);
    }
    f.median_ms = percentile(latency, 0.5);
    f.p99_ms = percentile(latency, 0.99);
    return f;
}

/// Every attack an unauthenticated peer can make, each on its own thread, until stopped. They
/// begin once the real session is up: wrong tokens lock their address (loopback, here shared
/// with the headset) out of new sessions, by design, but never touch a running one.
struct Attackers {
    explicit Attackers(const Server& server) {
        const int port = server.port();
        const auto sessions_before = server.stats().sessions;
        gate = std::thread([this, &server, sessions_before] {
            while (!stop && server.stats().sessions == sessions_before) std::this_thread::sleep_for(2ms);
            go = true;
        });
        // Wrong tokens as fast as the server answers, each HELLO naming a 1024 x 1024 pinhole.
        threads.emplace_back([this, port] {
            std::vector<std::uint8_t> block = {2, 0x00, 0x04, 0x00, 0x04};
            for (double v : {500.0, 500.0, 512.0, 512.0, 0.1, 0.01, 0.0, 0.0, 0.001}) {
                std::uint8_t b[8];
                std::memcpy(b, &v, 8);
                block.insert(block.end(), b, b + 8);
            }
            Hello h = hello("not the token");
            h.camera_block = block;
            wait_for_go();
            while (!stop) try {
                    Client c("127.0.0.1", port, 1s);
                    c.send(h);
                    ++wrong_tokens;
                    for (int i = 0; i < 20 && !c.closed(); ++i) (void)c.receive(50ms);
                    std::this_thread::sleep_for(1ms);
                } catch (const std::exception&) {
                }
        });
        // Connections that never send a byte, reopened as they are closed.
        threads.emplace_back([this, port] {
            std::vector<detail::Fd> open;
            wait_for_go();
            while (!stop) {
                std::erase_if(open, [](detail::Fd& fd) {
                    char b[256];
                    return ::recv(fd.get(), b, sizeof b, MSG_DONTWAIT) == 0;
                });
                while (open.size() < 48) try {
                        open.push_back(detail::connect_tcp("127.0.0.1", port, 1s));
                        ++silent;
                    } catch (const std::exception&) {
                        break;
                    }
                std::this_thread::sleep_for(5ms);
            }
        });
        // Garbage, and a HELLO header trickled a byte at a time.
        threads.emplace_back([this, port] {
            const auto hello_bytes = encode(hello("not the token"), 0);
            wait_for_go();
            while (!stop) try {
                    Client g("127.0.0.1", port, 1s);
                    g.send_bytes(std::vector<std::uint8_t>(64, 0xAB));
                    Client t("127.0.0.1", port, 1s);
                    for (std::size_t i = 0; i < 8 && !stop; ++i) {
                        t.send_bytes({hello_bytes[i]});
                        std::this_thread::sleep_for(20ms);
                    }
                    ++garbage;
                } catch (const std::exception&) {
                }
        });
    }
    ~Attackers() {
        stop = true;
        gate.join();
        for (auto& t : threads) t.join();
    }
    /// Attackers run at SCHED_IDLE: on this 2-core machine an attacker's own loop would
    /// otherwise take the session's CPU, which measures the machine, not the server (the decoy
    /// run, EASYREG_LOAD_DECOY, shows that share). What remains is what the server pays.
    void wait_for_go() const {
        sched_param p{};
        ::pthread_setschedparam(::pthread_self(), SCHED_IDLE, &p);
        while (!go && !stop) std::this_thread::sleep_for(2ms);
    }
    std::thread gate;
    std::atomic<bool> stop{false}, go{false};
    std::atomic<int> wrong_tokens{0}, silent{0}, garbage{0};
    std::vector<std::thread> threads;
};

TEST(ServerLoad, UnauthenticatedAttacksDoNotSlowTheHeadsetsSession) {
    ServerConfig c = fast_config();
    c.token = kToken;
    c.idle_timeout_s = 5.0;
    Harness quiet_server(c);
    (void)play_session(quiet_server);  // warm-up: first registration, caches
    const Figures quiet = play_session(quiet_server);

    Harness attacked_server(c);
    (void)play_session(attacked_server);
    Figures attacked;
    int wrong = 0, silent = 0, garbage = 0;
    {
        // EASYREG_LOAD_DECOY: attack another server on this machine instead (what the attackers'
        // own CPU costs, apart from the server's).
        Harness decoy(c);
        const bool at_decoy = std::getenv("EASYREG_LOAD_DECOY") != nullptr;
        Attackers attackers(at_decoy ? *decoy.server : *attacked_server.server);
        if (at_decoy) {
            Client d("127.0.0.1", decoy.server->port());
            say_hello(d, hello(kToken));
            d.close();
        }
        attacked = play_session(attacked_server);
        wrong = attackers.wrong_tokens, silent = attackers.silent, garbage = attackers.garbage;
    }
    const auto stats = attacked_server.server->stats();
    std::printf("quiet: %d POSEs, latency median %.2f ms, p99 %.2f ms\n", quiet.answered, quiet.median_ms, quiet.p99_ms);
    std::printf("attacked: %d POSEs, latency median %.2f ms, p99 %.2f ms; %d wrong tokens, %d silent connections, "
                "%d garbage/trickle pairs; server: %llu refused auth, %llu busy, %llu timeouts\n",
                attacked.answered, attacked.median_ms, attacked.p99_ms, wrong, silent, garbage,
                static_cast<unsigned long long>(stats.rejected_auth), static_cast<unsigned long long>(stats.rejected_busy),
                static_cast<unsigned long long>(stats.timeouts));
    EXPECT_GT(wrong, 20);
    EXPECT_GT(silent, 48);
    EXPECT_GT(garbage, 5);
    // Every frame still answered; latency within noise of the quiet run (this machine has 2
    // cores, which the attackers' own threads share: the bounds leave room for that).
    EXPECT_GE(attacked.answered, quiet.answered - 2);
    EXPECT_LE(attacked.median_ms, quiet.median_ms * 1.5 + 1.0);
    EXPECT_LE(attacked.p99_ms, quiet.p99_ms * 2.0 + 5.0);
}

}  // namespace
}  // namespace easyreg::net
