// Viewer connections over real loopback sockets: a display-only client (HELLO flags bit 2)
// sees every POSE and STATUS of the session whatever its source, steers it with COMMAND and
// ROI, is capped and refused what it may not send; and a headset served on the bundled camera
// table without sending its own is warned, in the log and in STATUS.
#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/sim/simulator_source.hpp"
#include "server_harness.hpp"

namespace easyreg::net {
namespace {

Hello viewer_hello(const std::string& token = "") {
    Hello h = hello(token);
    h.device = "test display";
    h.viewer = true;
    return h;
}

/// A viewer on its own thread: keeps the connection alive with PINGs, records every POSE and
/// STATUS, and sends `commands[k]` once it has seen `command_after[k]` POSEs.
struct Viewer {
    explicit Viewer(int port, std::vector<std::pair<std::size_t, Command>> commands = {})
        : client("127.0.0.1", port), commands_(std::move(commands)) {
        welcome = say_hello(client, viewer_hello());
        thread = std::thread([this] { run(); });
    }
    ~Viewer() { stop(); }
    void stop() {
        done = true;
        if (thread.joinable()) thread.join();
    }
    void run() {
        auto last_ping = std::chrono::steady_clock::now();
        std::size_t next_command = 0;
        while (!done) {
            if (std::chrono::steady_clock::now() - last_ping > 300ms) {
                client.send(Ping{1});
                last_ping = std::chrono::steady_clock::now();
            }
            std::optional<Message> m;
            try {
                m = client.receive(50ms);
            } catch (const std::exception&) {
                closed = true;
                return;
            }
            if (!m) continue;
            std::lock_guard lock(mutex);
            if (const auto* p = std::get_if<PoseMessage>(&*m)) poses.push_back(*p);
            if (const auto* s = std::get_if<StatusMessage>(&*m)) status.push_back(nlohmann::json::parse(s->json));
            if (const auto* e = std::get_if<ErrorMessage>(&*m)) errors.push_back(*e);
            if (next_command < commands_.size() && poses.size() >= commands_[next_command].first)
                client.send(CommandMessage{commands_[next_command++].second});
        }
    }
    std::size_t events(const std::string& name) {
        std::lock_guard lock(mutex);
        return static_cast<std::size_t>(std::count_if(status.begin(), status.end(), [&](const nlohmann::json& j) {
            return j.value("event", "") == name;
        }));
    }

    Client client;
    Welcome welcome;
    std::thread thread;
    std::atomic<bool> done{false}, closed{false};
    std::mutex mutex;
    std::vector<PoseMessage> poses;
    std::vector<nlohmann::json> status;
    std::vector<ErrorMessage> errors;

private:
    std::vector<std::pair<std::size_t, Command>> commands_;
};

SimulatedSession play_session(Harness& h, int frames) {
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = frames;
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    SimulatedHeadsetOptions o;
    o.port = h.server->port();
    return run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
}

TEST(Viewers, SeeEveryPoseTheHeadsetGetsInOrder) {
    Harness h;
    Viewer a(h.server->port()), b(h.server->port());
    EXPECT_TRUE(a.welcome.viewer);
    const SimulatedSession s = play_session(h, 90);
    std::this_thread::sleep_for(300ms);  // the viewers' last POSEs
    a.stop();
    b.stop();
    std::vector<std::uint64_t> headset;
    for (const auto& f : s.frames)
        if (f.answered) headset.push_back(f.sequence);
    ASSERT_GE(headset.size(), 80u);
    for (Viewer* v : {&a, &b}) {
        // Every POSE the headset got, in the same order and equal. (The viewers' queue is the
        // deeper one: under load the headset's may drop a catch-up POSE the viewers still get.)
        std::size_t i = 0;
        for (const PoseMessage& p : v->poses) {
            if (i < headset.size() && p.frame_sequence == headset[i]) {
                const auto& f = s.frames[headset[i++]];
                EXPECT_EQ(p.state, f.state);
                EXPECT_EQ(p.T_camera_model.matrix(), f.T_camera_model.matrix());
            }
        }
        EXPECT_EQ(i, headset.size()) << "a viewer missed POSEs the headset got (or got them out of order)";
        EXPECT_LE(v->poses.size(), s.frames.size());
        EXPECT_GE(v->events("registered"), 1u);
        EXPECT_GE(v->events("correction_applied"), 1u);  // events of the headset's own inputs too
        EXPECT_TRUE(v->errors.empty());
    }
    EXPECT_EQ(h.server->stats().viewers, 2u);
}

TEST(Viewers, CommandsFromAViewerSteerTheSession) {
    Harness h;
    // A display app: pause after 30 POSEs, resume 20 POSEs later.
    Viewer v(h.server->port(), {{30, Command::pause}, {50, Command::resume}});
    const SimulatedSession s = play_session(h, 135);
    v.stop();
    std::size_t paused = 0, tracking_after_pause = 0;
    for (const auto& f : s.frames) {
        if (f.answered && f.reason == PoseReason::paused) ++paused;
        else if (paused > 0 && f.answered && f.state == TrackingState::tracking) ++tracking_after_pause;
    }
    EXPECT_GE(paused, 10u) << "the viewer's pause did not reach the session";
    EXPECT_GE(tracking_after_pause, 30u) << "the viewer's resume did not reach the session";
    // The acknowledgements go to the headset as well as to every viewer.
    std::size_t acks = 0;
    for (const auto& text : s.status) acks += nlohmann::json::parse(text).value("event", "") == "command";
    EXPECT_EQ(acks, 2u);
    EXPECT_EQ(v.events("command"), 2u);
}

TEST(Viewers, AreCappedSendNoFramesAndLeaveTheHeadsetSlotFree) {
    ServerConfig config = fast_config();
    config.max_viewers = 2;
    Harness h(config);
    Viewer a(h.server->port()), b(h.server->port());
    {
        Client third("127.0.0.1", h.server->port());
        ASSERT_TRUE(third.send(viewer_hello()));
        EXPECT_TRUE(expect_error(third, ErrorCode::busy));
    }
    {
        Client headset("127.0.0.1", h.server->port());  // viewers do not hold the session slot
        EXPECT_NO_THROW(say_hello(headset, hello()));
    }
    a.stop();
    ASSERT_TRUE(a.client.send(FrameMessage{shared().frames[0]}));
    EXPECT_TRUE(expect_error(a.client, ErrorCode::unexpected_message));
    {
        Client c("127.0.0.1", h.server->port());
        Hello with_camera = viewer_hello();
        with_camera.camera = shared().camera;
        ASSERT_TRUE(c.send(with_camera));
        EXPECT_TRUE(expect_error(c, ErrorCode::malformed));
    }
    {
        ServerConfig tokened = fast_config();
        tokened.token = "secret-token";
        Harness t(tokened);
        Client c("127.0.0.1", t.server->port());
        ASSERT_TRUE(c.send(viewer_hello("wrong")));
        EXPECT_TRUE(expect_error(c, ErrorCode::auth_failed));
    }
    b.stop();
    EXPECT_FALSE(b.closed);
}

TEST(Viewers, WatchASessionWhoseFramesComeFromAnotherSource) {
    ServerConfig config = fast_config();
    config.accept_headsets = false;
    config.frame_source = "the simulator";
    Harness h(config);
    {
        Client headset("127.0.0.1", h.server->port());
        ASSERT_TRUE(headset.send(hello()));
        EXPECT_TRUE(expect_error(headset, ErrorCode::unexpected_message));
    }
    Viewer v(h.server->port());
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = 45;
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    sim::SimulatorSource source(simulator, shared().model, shared().camera);
    h.core.run(source);  // not live: the viewer's sink is waited for, so nothing is dropped
    std::this_thread::sleep_for(200ms);
    v.stop();
    ASSERT_EQ(v.poses.size(), 45u);
    for (std::size_t i = 0; i < v.poses.size(); ++i) EXPECT_EQ(v.poses[i].frame_sequence, i);
    EXPECT_EQ(v.poses.back().state, TrackingState::tracking);
    EXPECT_GE(v.events("registered"), 1u);
}

/// The STATUS messages a headset gets in its first second or so.
std::vector<nlohmann::json> first_status(Harness& h, const Hello& hello_message) {
    Client c("127.0.0.1", h.server->port());
    say_hello(c, hello_message);
    std::vector<nlohmann::json> out;
    const auto until = std::chrono::steady_clock::now() + 1500ms;
    while (std::chrono::steady_clock::now() < until) {
        c.send(Ping{0});
        if (auto m = c.receive(100ms); m && std::holds_alternative<StatusMessage>(*m))
            out.push_back(nlohmann::json::parse(std::get<StatusMessage>(*m).json));
    }
    return out;
}

TEST(Server, AHeadsetServedOnTheBundledTableWithoutItsOwnIsWarned) {
    ServerConfig config = fast_config();
    config.camera_is_bundled = true;
    Harness h(config);
    const auto warned = first_status(h, hello());
    ASSERT_FALSE(warned.empty());
    EXPECT_EQ(warned.front().value("event", ""), "warning");
    EXPECT_NE(warned.front().value("message", "").find("bundled AHAT table"), std::string::npos);
    bool tick_says_so = false;
    for (const auto& j : warned)
        if (j.value("event", "") == "status")
            tick_says_so = j.value("camera", "") == "bundled" && j.value("warning", "").find("--camera") != std::string::npos;
    EXPECT_TRUE(tick_says_so) << "the 1 Hz STATUS does not carry the warning";

    Hello with_table = hello();
    with_table.camera = shared().camera;
    std::size_t ticks = 0;
    for (const auto& j : first_status(h, with_table)) {
        EXPECT_NE(j.value("event", ""), "warning");
        EXPECT_FALSE(j.contains("warning"));
        if (j.value("event", "") == "status") {
            ++ticks;
            EXPECT_EQ(j.value("camera", ""), "headset");
        }
    }
    EXPECT_GE(ticks, 1u) << "no 1 Hz STATUS arrived to check";
}

}  // namespace
}  // namespace easyreg::net
