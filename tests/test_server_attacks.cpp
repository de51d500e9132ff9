// The server under attack from anyone who can reach its port, over real loopback sockets:
// each test reproduces an attack an adversarial review found (issue #18) and asserts the
// fixed behaviour — the real headset keeps its session or gets one, and what an
// unauthenticated peer costs is bounded.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <thread>

#include "easyreg/core/errors.hpp"
#include "easyreg/net/log_text.hpp"
#include "easyreg/net/rate_limit.hpp"
#include "easyreg/net/session_config.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/net/token.hpp"
#include "server_harness.hpp"

namespace easyreg::net {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr const char* kToken = "correct horse battery";

/// A 1024 x 1024 pinhole with distortion: 77 bytes that cost ~0.8 s of per-pixel work to build.
std::vector<std::uint8_t> big_pinhole_block() {
    std::vector<std::uint8_t> b = {2, 0x00, 0x04, 0x00, 0x04};  // kind 2: pinhole
    for (double v : {500.0, 500.0, 512.0, 512.0, 0.1, 0.01, 0.0, 0.0, 0.001}) {
        std::uint8_t bytes[8];
        std::memcpy(bytes, &v, 8);
        b.insert(b.end(), bytes, bytes + 8);
    }
    return b;
}

/// The ERROR a HELLO gets (nullopt: WELCOME or nothing).
std::optional<ErrorMessage> error_for(Client& c, const Hello& h, std::chrono::milliseconds within = 3s) {
    (void)c.send(h);  // may fail when the server closed it already: then receive sees the close
    const auto deadline = Clock::now() + within;
    try {
        while (Clock::now() < deadline) {
            const auto m = c.receive(50ms);
            if (m && std::holds_alternative<ErrorMessage>(*m)) return std::get<ErrorMessage>(*m);
            if (m && std::holds_alternative<Welcome>(*m)) return std::nullopt;
        }
    } catch (const std::runtime_error&) {
    }
    return std::nullopt;
}

TEST(ServerAttacks, WrongTokenHellosWithCostlyCamerasAreRefusedBeforeAnyPixelWork) {
    ServerConfig c = fast_config();
    c.token = kToken;
    Harness h(c);
    Hello attack = hello("wrong token!");
    attack.camera_block = big_pinhole_block();
    // Before: each such HELLO held the network thread ~0.8 s (20 of them: ~16 s).
    const auto t0 = Clock::now();
    for (int i = 0; i < 20; ++i) {
        Client a("127.0.0.1", h.server->port());
        // ERROR auth_failed, or (its address out of guesses) closed unread.
        if (const auto e = error_for(a, attack)) EXPECT_EQ(e->code, ErrorCode::auth_failed);
        else EXPECT_TRUE(a.closed());
    }
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 4.0);
}

TEST(ServerAttacks, AHeadsetsCostlyCameraIsBuiltOffTheNetworkThread) {
    ServerConfig c = fast_config();
    c.token = kToken;
    Harness h(c);
    // The real headset (right token) sends the costly camera: it is built while another
    // connection is served (a viewer says HELLO and gets WELCOME meanwhile).
    Client headset("127.0.0.1", h.server->port());
    Hello real = hello(kToken);
    real.camera_block = big_pinhole_block();
    real.device = "the real headset";
    ASSERT_TRUE(headset.send(real));
    Client viewer("127.0.0.1", h.server->port());
    Hello v = hello(kToken);
    v.viewer = true;
    ASSERT_NO_THROW(say_hello(viewer, v));
    bool welcomed = false;
    const auto deadline = Clock::now() + 10s;
    while (!welcomed && Clock::now() < deadline)
        if (auto m = headset.receive(100ms)) {
            ASSERT_FALSE(std::holds_alternative<ErrorMessage>(*m)) << std::get<ErrorMessage>(*m).text;
            welcomed = std::holds_alternative<Welcome>(*m);
        }
    EXPECT_TRUE(welcomed);
    // Its frames must match the camera it sent: a 512 x 512 FRAME is refused.
    ASSERT_TRUE(headset.send(FrameMessage{shared().frames[0]}));
    EXPECT_TRUE(expect_error(headset, ErrorCode::bad_frame));
}

TEST(ServerAttacks, HelloCamerasThatMapNoRayGetBadCameraAndTheServerGoesOn) {
    Harness h;
    Hello bad = hello();
    bad.camera_block = big_pinhole_block();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::memcpy(bad.camera_block.data() + 5, &nan, 8);  // fx = NaN
    {
        Client c("127.0.0.1", h.server->port());
        const auto e = error_for(c, bad);
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, ErrorCode::bad_camera) << e->text;
    }
    const double tiny = 1e-300;
    std::memcpy(bad.camera_block.data() + 5, &tiny, 8);
    std::memcpy(bad.camera_block.data() + 13, &tiny, 8);
    {
        Client c("127.0.0.1", h.server->port());
        const auto e = error_for(c, bad);
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, ErrorCode::bad_camera) << e->text;
    }
    Client good("127.0.0.1", h.server->port());
    EXPECT_NO_THROW(say_hello(good, hello()));
}

/// Connections that connect and never send a byte, reopened as the server closes them.
struct SilentFlood {
    SilentFlood(int port, int connections) {
        thread = std::thread([this, port, connections] {
            std::vector<detail::Fd> open;
            while (!stop) {
                open.erase(std::remove_if(open.begin(), open.end(),
                                          [](detail::Fd& fd) {
                                              char b[256];
                                              const ssize_t n = ::recv(fd.get(), b, sizeof b, MSG_DONTWAIT);
                                              return n == 0;  // the server closed it
                                          }),
                           open.end());
                while (static_cast<int>(open.size()) < connections) {
                    open.push_back(detail::connect_tcp("127.0.0.1", port, 1s));
                    ++opened;
                }
                std::this_thread::sleep_for(5ms);
            }
        });
    }
    ~SilentFlood() {
        stop = true;
        thread.join();
    }
    std::atomic<bool> stop{false};
    std::atomic<int> opened{0};
    std::thread thread;
};

TEST(ServerAttacks, SilentConnectionsCannotLockTheHeadsetOut) {
    for (const std::string token : {"", kToken}) {
        ServerConfig c = fast_config();
        c.token = token;
        c.max_pending = 8;
        Harness h(c);
        SilentFlood flood(h.server->port(), 24);  // three times the waiting slots, reopened at once
        std::this_thread::sleep_for(300ms);
        int second_tries = 0;
        for (int attempt = 0; attempt < 3; ++attempt) {
            Hello real = hello(token);
            real.device = "headset " + std::to_string(attempt);
            // A headset reconnects when refused (the C# client does): it may lose one race
            // against a burst of fresh connections that arrived while its HELLO was in flight
            // (a starved client thread), never more.
            bool welcomed = false;
            for (int tries = 0; tries < 2 && !welcomed; ++tries) {
                Client headset("127.0.0.1", h.server->port());
                try {
                    say_hello(headset, real);
                    welcomed = true;
                } catch (const std::runtime_error& e) {
                    ++second_tries;
                    EXPECT_NE(std::string(e.what()).find("busy"), std::string::npos) << e.what();
                }
            }
            EXPECT_TRUE(welcomed) << "token '" << token << "', attempt " << attempt;
            std::this_thread::sleep_for(100ms);
        }
        EXPECT_LE(second_tries, 1);
        EXPECT_GT(flood.opened.load(), 24);
        EXPECT_GE(h.server->stats().rejected_busy, 1u);  // silent ones were closed to make room
    }
}

TEST(ServerAttacks, TheSameDeviceTakesOverItsStaleSessionAtOnce) {
    Harness h;  // idle timeout 1.5 s
    Client dropped("127.0.0.1", h.server->port());
    ASSERT_NO_THROW(say_hello(dropped, hello()));
    // Live (it just spoke): the same device name is refused.
    {
        Client again("127.0.0.1", h.server->port());
        const auto e = error_for(again, hello());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, ErrorCode::busy);
    }
    std::this_thread::sleep_for(700ms);  // its link died: nothing more from it
    {
        Client other("127.0.0.1", h.server->port());
        Hello o = hello();
        o.device = "someone else's headset";
        const auto e = error_for(other, o);
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, ErrorCode::busy);
    }
    Client back("127.0.0.1", h.server->port());
    EXPECT_NO_THROW(say_hello(back, hello()));
    EXPECT_TRUE(expect_error(dropped, ErrorCode::superseded));
    EXPECT_EQ(h.server->stats().superseded, 1u);
    Frame f = shared().frames[0];
    ASSERT_TRUE(back.send(FrameMessage{f}));
    bool posed = false;
    for (int i = 0; i < 100 && !posed; ++i)
        if (auto m = back.receive(100ms)) posed = std::holds_alternative<PoseMessage>(*m);
    EXPECT_TRUE(posed);
}

TEST(ServerAttacks, WrongTokensAreLimitedPerAddressAndTheLogStaysSmall) {
    ServerConfig c = fast_config();
    c.token = kToken;
    Harness h(c);
    int compared = 0, limited = 0;
    for (int i = 0; i < 60; ++i) {
        Client a("127.0.0.1", h.server->port());
        const auto e = error_for(a, hello("guess " + std::to_string(i)));
        if (!e) {  // closed unread: the address is out of guesses (told once a second)
            EXPECT_TRUE(a.closed());
            ++limited;
            continue;
        }
        ASSERT_EQ(e->code, ErrorCode::auth_failed);
        if (e->text.find("too many wrong tokens") != std::string::npos) ++limited;
        else ++compared;
    }
    // A burst of 5, then about one a second: 60 tries in well under 10 s compare at most ~15.
    EXPECT_GE(compared, 5);
    EXPECT_LE(compared, 15);
    EXPECT_EQ(compared + limited, 60);
    std::this_thread::sleep_for(1200ms);  // the right token, once the address has a guess again
    EXPECT_EQ(h.server->stats().rejected_auth, 60u);
    Client good("127.0.0.1", h.server->port());
    EXPECT_NO_THROW(say_hello(good, hello(kToken)));
}

TEST(ServerAttacks, RateLimitersHoldTheirBudgets) {
    const auto t0 = Clock::now();
    PerHostLimiter limiter(5, 1, 3);
    for (int i = 0; i < 5; ++i) {
        EXPECT_TRUE(limiter.allowed("1.2.3.4", t0));
        limiter.charge("1.2.3.4", t0);
    }
    EXPECT_FALSE(limiter.allowed("1.2.3.4", t0));
    EXPECT_TRUE(limiter.allowed("5.6.7.8", t0));  // per address
    EXPECT_NEAR(limiter.wait_s("1.2.3.4", t0), 1.0, 1e-9);
    EXPECT_TRUE(limiter.allowed("1.2.3.4", t0 + 1s));
    for (int i = 0; i < 100; ++i) limiter.charge("10.0.0." + std::to_string(i), t0);
    EXPECT_LE(limiter.hosts(), 3u);  // a spray of addresses does not grow memory

    LogThrottle log(5, 10);
    std::uint64_t suppressed = 0;
    int admitted = 0;
    for (int i = 0; i < 1000; ++i) admitted += log.admit(t0, suppressed);
    EXPECT_EQ(admitted, 10);
    EXPECT_TRUE(log.admit(t0 + 1s, suppressed));
    EXPECT_EQ(suppressed, 990u);
}

TEST(ServerAttacks, PeerTextCannotForgeLogLines) {
    EXPECT_EQ(log_safe("HoloLens 2"), "HoloLens 2");
    EXPECT_EQ(log_safe("x\n[2026-12-21 10:00:00] [info] session 1 closed"), "x\\x0a[2026-12-21 10:00:00] [info] session 1 closed");
    EXPECT_EQ(log_safe("\x1b[2Jcleared"), "\\x1b[2Jcleared");
    EXPECT_EQ(log_safe("Wirbels\xe4ule"), "Wirbels\\xe4ule");
    EXPECT_EQ(log_safe(std::string(1000, 'a'), 10), "aaaaaaaaaa...(1000 bytes)");
}

TEST(ServerAttacks, WeakTokensAreRefusedAtStart) {
    EXPECT_FALSE(token_problem("").has_value());
    EXPECT_FALSE(token_problem(kToken).has_value());
    EXPECT_TRUE(token_problem(" ").has_value());
    EXPECT_TRUE(token_problem("short").has_value());
    EXPECT_TRUE(token_problem(" leading-space").has_value());
    EXPECT_TRUE(token_problem("new\nline-token").has_value());
    TrackingPipeline p(shared().model, shared().camera);
    session::SessionCore core(p);
    ServerConfig c = fast_config();
    c.token = " ";
    EXPECT_THROW(Server(c, core), std::invalid_argument);
}

/// Counts TOOL_POINTS, ROI and COMMAND events as the session core hands them to its sinks.
struct EventCounter : session::SessionSink {
    void on_event(const session::SessionEvent& e, std::uint64_t) override {
        if (std::holds_alternative<ToolPointsMessage>(e)) ++tool_points;
        if (std::holds_alternative<CommandMessage>(e)) ++commands;
    }
    std::atomic<int> tool_points{0}, commands{0};
};

TEST(ServerAttacks, ToolPointsAndCommandFloodsAreBounded) {
    ServerConfig c = fast_config();
    c.idle_timeout_s = 30;
    TrackingPipeline pipeline(shared().model, shared().camera);
    session::SessionCore core(pipeline, {c.status_interval_s});
    auto counter = std::make_shared<EventCounter>();
    core.add_sink(counter, {"count", 64});
    Server server(c, core);
    server.start();
    Client flood("127.0.0.1", server.port());
    ASSERT_NO_THROW(say_hello(flood, hello()));
    ToolPointsMessage big;
    big.points_mm.assign(kMaxToolPoints, Vec3(1, 2, 400));
    const auto t0 = Clock::now();
    int sent = 0;
    while (Clock::now() - t0 < 2s) {
        ASSERT_TRUE(flood.send(big) && flood.send(CommandMessage{Command::register_now})) << "after " << sent;
        ++sent;
        while (auto m = flood.receive(0ms))
            ASSERT_FALSE(std::holds_alternative<ErrorMessage>(*m)) << std::get<ErrorMessage>(*m).text;
    }
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::this_thread::sleep_for(500ms);
    server.stop();
    ASSERT_GT(sent, 50);  // it really flooded (each TOOL_POINTS is 240 kB)
    // At most one TOOL_POINTS per 0.2 s (plus the one held at the end), 40 + 20/s commands.
    EXPECT_LE(counter->tool_points.load(), static_cast<int>(s / 0.2) + 2);
    EXPECT_GE(counter->tool_points.load(), 2);
    EXPECT_LE(counter->commands.load(), static_cast<int>(40 + 20 * s) + 2);
    const auto stats = server.stats();
    EXPECT_GE(stats.tool_points_superseded + counter->tool_points.load(), static_cast<std::uint64_t>(sent) - 1);
    EXPECT_GE(stats.steering_dropped, static_cast<std::uint64_t>(sent) - static_cast<std::uint64_t>(40 + 20 * s) - 2);
}

std::string config_error(const std::string& text) {
    const test::TempDir dir;
    const auto path = dir / "attack_config.json";
    std::ofstream(path) << text;
    SessionConfig c;
    try {
        apply_config_file(path.string(), c);
    } catch (const InputError& e) {
        return e.what();
    }
    return "accepted";
}

TEST(ServerAttacks, NonsenseConfigurationValuesAreRefusedByName) {
    EXPECT_NE(config_error(R"({"server": {"send_timeout_s": -1}})").find("server.send_timeout_s"), std::string::npos);
    EXPECT_NE(config_error(R"({"server": {"idle_timeout_s": 0}})").find("server.idle_timeout_s"), std::string::npos);
    EXPECT_NE(config_error(R"({"server": {"queue_frames": -1}})").find("server.queue_frames"), std::string::npos);
    EXPECT_NE(config_error(R"({"server": {"queue_frames": "10"}})").find("server.queue_frames"), std::string::npos);
    EXPECT_NE(config_error(R"({"server": {"hello_timeout_s": true}})").find("server.hello_timeout_s"), std::string::npos);
    EXPECT_NE(config_error(R"({"server": {"queue_frames": 2.5}})").find("server.queue_frames"), std::string::npos);
    // Gate values that would switch the quality gate off.
    EXPECT_NE(config_error(R"({"gate": {"max_rmse_mm": 1e9}})").find("gate.max_rmse_mm"), std::string::npos);
    EXPECT_NE(config_error(R"({"gate": {"min_inlier_fraction": 0}})").find("gate.min_inlier_fraction"), std::string::npos);
    EXPECT_NE(config_error(R"({"gate": {"min_silhouette_fraction": 0.1}})").find("gate.min_silhouette_fraction"), std::string::npos);
    EXPECT_NE(config_error(R"({"gate": {"min_scene_points": 0}})").find("gate.min_scene_points"), std::string::npos);
    EXPECT_NE(config_error(R"({"gate": {"max_speed_mm_s": 1e12}})").find("gate.max_speed_mm_s"), std::string::npos);
    EXPECT_NE(config_error(R"({"pipeline": {"tracking_pixel_stride": 0}})").find("pipeline.tracking_pixel_stride"),
              std::string::npos);
    // An integer no int holds was cast regardless (undefined), then passed the range check.
    EXPECT_NE(config_error(R"({"pipeline": {"tracking_pixel_stride": 4294967298}})").find("pipeline.tracking_pixel_stride"),
              std::string::npos);
    EXPECT_NE(config_error(R"({"pipeline": {"correction_max_offset_mm": 500}})").find("pipeline.correction_max_offset_mm"),
              std::string::npos);
    // Nested 100,000 deep (it overflowed the stack when its error message quoted the value).
    EXPECT_NE(config_error(R"({"pipeline": {"box_margin_mm": )" + std::string(100000, '[') + std::string(100000, ']') + "}}")
                  .find("nested deeper than 64"),
              std::string::npos);
    EXPECT_EQ(config_error(R"({"server": {"send_timeout_s": 1, "idle_timeout_s": 20, "queue_frames": 32},
                              "gate": {"max_rmse_mm": 2.0}, "pipeline": {"correction_max_offset_mm": 20}})"),
              "accepted");
}

TEST(ServerAttacks, ServesOverIpv6Loopback) {
    ServerConfig c = fast_config();
    c.bind = "::1";
    TrackingPipeline p(shared().model, shared().camera);
    session::SessionCore core(p);
    std::unique_ptr<Server> server;
    try {
        server = std::make_unique<Server>(c, core);
    } catch (const std::runtime_error& e) {
        GTEST_SKIP() << "no IPv6 loopback here: " << e.what();
    }
    server->start();
    Client headset("::1", server->port());
    EXPECT_NO_THROW(say_hello(headset, hello()));  // ::1 is loopback: no token needed
    server->stop();
}

}  // namespace
}  // namespace easyreg::net
