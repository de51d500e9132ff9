// The server over real loopback sockets: a simulated headset registers and tracks end to end;
// bad clients (garbage, wrong magic, oversized, stalled, truncated, wrong token, a second
// client) each get their ERROR and the server goes on serving the next one; a recording made
// while serving replays to the same poses.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/net/client.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/session/recording_sink.hpp"
#include "easyreg/session/recording_source.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/sim/scenario.hpp"
#include "server_harness.hpp"
#include "test_support.hpp"

namespace easyreg::net {
namespace {

using namespace std::chrono_literals;

/// A fresh client says HELLO, sends one frame and gets its POSE: the server is serving.
void expect_serving(Harness& h, std::uint64_t sequence = 1000) {
    Client c("127.0.0.1", h.server->port());
    ASSERT_NO_THROW(say_hello(c, hello()));
    Frame f = shared().frames[0];
    f.sequence = sequence;
    ASSERT_TRUE(c.send(FrameMessage{f}));
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < deadline) {
        const auto m = c.receive(200ms);
        if (m && std::holds_alternative<PoseMessage>(*m)) {
            const auto& p = std::get<PoseMessage>(*m);
            EXPECT_EQ(p.frame_sequence, sequence);
            EXPECT_NE(p.reason, PoseReason::paused) << "a new session inherited the last one's pause";
            return;
        }
    }
    ADD_FAILURE() << "no POSE for the frame";
}

TEST(Server, GarbageBytesGetAnErrorAndTheNextClientIsServed) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());
        std::vector<std::uint8_t> garbage(200);
        for (std::size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<std::uint8_t>(i * 131 + 7);
        ASSERT_TRUE(c.send_bytes(garbage));
        EXPECT_TRUE(expect_error(c, ErrorCode::bad_magic));
    }
    expect_serving(h);
    EXPECT_EQ(h.server->stats().protocol_errors, 1u);
}

TEST(Server, WrongVersionAndOversizedLengthAreRefusedFromTheHeader) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        auto bytes = encode(Ping{1}, 1);
        bytes[4] = 9;  // version 9
        ASSERT_TRUE(c.send_bytes(bytes));
        EXPECT_TRUE(expect_error(c, ErrorCode::unsupported_version));
    }
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        auto bytes = encode(FrameMessage{shared().frames[0]}, 1);
        const std::uint32_t huge = 0xFFFFFF00u;
        std::memcpy(bytes.data() + 8, &huge, 4);
        bytes.resize(kHeaderBytes);  // the header alone must be enough to refuse it
        ASSERT_TRUE(c.send_bytes(bytes));
        EXPECT_TRUE(expect_error(c, ErrorCode::too_large, 1s));
    }
    expect_serving(h);
}

TEST(Server, StalledMessageTimesOutAndTheServerGoesOn) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        const auto bytes = encode(FrameMessage{shared().frames[0]}, 1);
        ASSERT_TRUE(c.send_bytes(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + bytes.size() / 2)));
        EXPECT_TRUE(expect_error(c, ErrorCode::timeout));  // stall timeout 0.5 s
    }
    EXPECT_EQ(h.server->stats().timeouts, 1u);
    expect_serving(h);
}

TEST(Server, SilentConnectionsTimeOut) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());  // never says HELLO (timeout 1 s)
        EXPECT_TRUE(expect_error(c, ErrorCode::timeout));
    }
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));  // then silent (idle timeout 1.5 s)
        EXPECT_TRUE(expect_error(c, ErrorCode::timeout));
    }
    expect_serving(h);
}

TEST(Server, ConnectionsWithoutHelloDoNotHoldTheSession) {
    Harness h;
    Client silent("127.0.0.1", h.server->port());
    std::this_thread::sleep_for(100ms);
    Client headset("127.0.0.1", h.server->port());
    EXPECT_NO_THROW(say_hello(headset, hello()));
    ASSERT_TRUE(headset.send(CommandMessage{Command::pause}));
    std::this_thread::sleep_for(200ms);
    headset.close();  // paused, then gone: the next session must not start paused
    std::this_thread::sleep_for(200ms);
    expect_serving(h);
}

TEST(Server, DisconnectMidFrameThenReconnect) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        const auto bytes = encode(FrameMessage{shared().frames[0]}, 1);
        ASSERT_TRUE(c.send_bytes(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 1000)));
    }  // closed mid-frame
    std::this_thread::sleep_for(200ms);
    expect_serving(h);
    EXPECT_EQ(h.server->stats().frames_received, 1u);  // only the reconnected client's frame
}

TEST(Server, MessagesBeforeHelloAndServerMessagesFromTheHeadsetAreRefused) {
    Harness h;
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_TRUE(c.send(FrameMessage{shared().frames[0]}));
        EXPECT_TRUE(expect_error(c, ErrorCode::unexpected_message));
    }
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        ASSERT_TRUE(c.send(Welcome{"x", "y", 1}));
        EXPECT_TRUE(expect_error(c, ErrorCode::unexpected_message));
    }
    {
        Client c("127.0.0.1", h.server->port());
        ASSERT_NO_THROW(say_hello(c, hello()));
        Frame wrong = Frame::blank(256, 256, 500);
        ASSERT_TRUE(c.send(FrameMessage{wrong}));
        EXPECT_TRUE(expect_error(c, ErrorCode::bad_frame));
    }
    expect_serving(h);
}

TEST(Server, TokenIsCheckedAndRequiredBeyondLoopback) {
    ServerConfig c = fast_config();
    c.token = "correct horse";
    Harness h(c);
    {
        Client bad("127.0.0.1", h.server->port());
        ASSERT_TRUE(bad.send(hello("correct hors")));
        EXPECT_TRUE(expect_error(bad, ErrorCode::auth_failed));
    }
    {
        Client none("127.0.0.1", h.server->port());
        ASSERT_TRUE(none.send(hello("")));
        EXPECT_TRUE(expect_error(none, ErrorCode::auth_failed));
    }
    Client good("127.0.0.1", h.server->port());
    EXPECT_NO_THROW(say_hello(good, hello("correct horse")));
    EXPECT_EQ(h.server->stats().rejected_auth, 2u);

    TrackingPipeline p(shared().model, shared().camera);
    session::SessionCore core(p);
    ServerConfig open = fast_config();
    open.bind = "0.0.0.0";
    EXPECT_THROW(Server(open, core), std::invalid_argument);
}

TEST(Server, SecondClientGetsBusyWhileTheFirstKeepsItsSession) {
    Harness h;
    Client first("127.0.0.1", h.server->port());
    ASSERT_NO_THROW(say_hello(first, hello()));
    {
        Client silent("127.0.0.1", h.server->port());  // connected, no HELLO: holds nothing
        Client second("127.0.0.1", h.server->port());
        Hello other = hello();
        other.device = "another headset";  // the same device may take over its stale session
        ASSERT_TRUE(second.send(other));
        EXPECT_TRUE(expect_error(second, ErrorCode::busy));
    }
    ASSERT_TRUE(first.send(Ping{77}));
    bool pong = false;
    for (int i = 0; i < 20 && !pong; ++i)
        if (auto m = first.receive(100ms); m && std::holds_alternative<Pong>(*m)) pong = std::get<Pong>(*m).client_ticks == 77;
    EXPECT_TRUE(pong);
    EXPECT_EQ(h.server->stats().rejected_busy, 1u);
}

TEST(Server, SimulatedHeadsetRegistersAndTracksOverLoopback) {
    Harness h;
    sim::Scenario sc = sim::make_scenario(shared().mesh);  // skin: 6 mm range bias, corrected from tool points
    sc.sensor = sim::sensor_preset("classic");  // the served path's own accuracy: the realistic model's is EveryAnatomy's
    sc.frames = 90;
    const auto r = play(h, sc);
    EXPECT_GE(r["frames"]["processed"].get<int>(), 85);
    EXPECT_EQ(r["registration"]["first_tracking_frame"].get<int>(), 0);
    EXPECT_LT(r["registration"]["translation_error_mm"].get<double>(), 1.5);
    EXPECT_LT(r["registration"]["rotation_error_deg"].get<double>(), 1.0);
    const auto& t = r["tracking"];
    EXPECT_GE(t["tracked_frames"].get<int>(), 85);
    EXPECT_LT(t["translation_error_mm"]["median"].get<double>(), 1.0);
    EXPECT_LT(t["rotation_error_deg"]["median"].get<double>(), 0.5);
    EXPECT_EQ(t["wrong_but_tracking"].get<int>(), 0);
    EXPECT_EQ(t["lost_frames"].get<int>(), 0);
}

TEST(Server, FullOcclusionIsLostAtOnceAndFoundAgain) {
    Harness h;
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = 135;
    const Vec3 centre = sc.T_world_model(0.0) * bounding_box(shared().model.points).center();
    sim::Occluder drape;  // a drape held over the whole anatomy from 1.0 s to 1.8 s
    drape.center_mm = centre + Vec3(0, -60, 110);
    drape.radii_mm = Vec3(220, 120, 15);
    drape.material = "drape";
    drape.appear_s = 1.0;
    drape.disappear_s = 1.8;
    sc.occluders.push_back(drape);
    const auto r = play(h, sc);
    ASSERT_EQ(r["occlusions"].size(), 1u) << r.dump(2);
    const auto& o = r["occlusions"][0];
    ASSERT_FALSE(o["lost_after_frames"].is_null());
    EXPECT_LE(o["lost_after_frames"].get<int>(), 3);
    ASSERT_FALSE(o["tracking_again_after_s"].is_null());
    EXPECT_LE(o["tracking_again_after_s"].get<double>(), 1.0);
    EXPECT_EQ(r["tracking"]["wrong_but_tracking"].get<int>(), 0);
    EXPECT_GE(r["tracking"]["recoveries"].get<int>(), 1);
}

/// Every field of the pipeline's answer but the two wall-clock timings, which no replay can
/// reproduce (registration_ms, processing_ms).
void expect_same_result(const FrameResult& served, const FrameResult& replayed) {
    const std::string at = "frame " + std::to_string(served.frame_sequence);
    EXPECT_EQ(served.frame_sequence, replayed.frame_sequence) << at;
    EXPECT_EQ(served.host_ticks, replayed.host_ticks) << at;
    EXPECT_EQ(served.state, replayed.state) << at;
    EXPECT_EQ(served.reason, replayed.reason) << at;
    EXPECT_EQ(served.pose_valid, replayed.pose_valid) << at;
    EXPECT_EQ(served.registered, replayed.registered) << at;
    EXPECT_EQ(served.scene_points, replayed.scene_points) << at;
    EXPECT_EQ(served.rmse_mm, replayed.rmse_mm) << at;
    EXPECT_EQ(served.inlier_fraction, replayed.inlier_fraction) << at;
    EXPECT_EQ(served.T_camera_model.matrix(), replayed.T_camera_model.matrix()) << at;
    ASSERT_EQ(served.T_world_model.has_value(), replayed.T_world_model.has_value()) << at;
    if (served.T_world_model) EXPECT_EQ(served.T_world_model->matrix(), replayed.T_world_model->matrix()) << at;
    ASSERT_EQ(served.velocity.has_value(), replayed.velocity.has_value()) << at;
    if (served.velocity) {
        EXPECT_EQ(served.velocity->linear_mm_s, replayed.velocity->linear_mm_s) << at;
        EXPECT_EQ(served.velocity->angular_deg_s, replayed.velocity->angular_deg_s) << at;
        EXPECT_EQ(served.velocity->in_world, replayed.velocity->in_world) << at;
    }
}

TEST(Server, RecordingReplaysToTheServedPoses) {
    test::TempDir dir;
    const auto rec = dir / "served.ereg";
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.frames = 60;
    std::map<std::uint64_t, FrameOutcome> on_the_wire;
    std::vector<FrameResult> served;
    {
        Harness h(fast_config(), rec);
        const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
        SimulatedHeadsetOptions o;
        o.port = h.server->port();
        const auto s = run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
        for (const auto& f : s.frames)
            if (f.answered) on_the_wire[f.sequence] = f;
        h.server->stop();  // the core drains and closes every sink
        served = h.collected->results;
    }
    ASSERT_GE(served.size(), 55u);
    EXPECT_EQ(served.size(), on_the_wire.size()) << "every processed frame's POSE reached the headset";
    for (const auto& r : served) {  // the POSE carried the same answer (floats on the wire)
        const auto it = on_the_wire.find(r.frame_sequence);
        ASSERT_NE(it, on_the_wire.end()) << "frame " << r.frame_sequence;
        EXPECT_EQ(it->second.state, r.state);
        EXPECT_EQ(it->second.pose_valid, r.pose_valid);
        EXPECT_LT((it->second.T_camera_model.matrix() - r.T_camera_model.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    }

    // Replay exactly as `easyreg replay` does: the recording as the core's source.
    session::RecordingSource source(rec);
    EXPECT_FALSE(source.damage().any());
    ASSERT_TRUE(source.T_rig_camera().has_value()) << "the recording stores T_rig_camera";
    EXPECT_LT((source.T_rig_camera()->matrix() - sc.T_rig_camera.matrix()).norm(), 1e-12);
    EXPECT_GE(session::read_events(rec).size(), 3u);  // session start, ROI, tool points
    TrackingPipeline pipeline(shared().model, source.camera());
    session::SessionCore core(pipeline);
    auto replayed = std::make_shared<CollectingSink>();
    core.add_sink(replayed, {"collect", 4});  // a replay waits for its sinks: nothing is dropped
    core.run(source);
    EXPECT_EQ(source.records_read(), 60u);  // every frame the headset sent is in the recording
    ASSERT_EQ(replayed->results.size(), served.size());
    for (std::size_t i = 0; i < served.size(); ++i) expect_same_result(served[i], replayed->results[i]);
    EXPECT_EQ(core.sink_counts().at(0).frames_dropped, 0u);
}

}  // namespace
}  // namespace easyreg::net
