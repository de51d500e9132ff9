// The session core without sockets: sinks get every result in order; a slow sink drops
// (counted) with a live source and never holds tracking up, and makes a recording source wait
// instead, so nothing is lost; per-session counts start over; typed status events and their
// JSON; the events-file and JSON codecs, strict about keys.
#include <gtest/gtest.h>

#include <thread>

#include "easyreg/core/errors.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/anatomy_io.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/session/events_file.hpp"
#include "easyreg/session/recording_sink.hpp"
#include "easyreg/session/session_core.hpp"
#include "easyreg/sim/simulator_source.hpp"
#include "test_support.hpp"

namespace easyreg::session {
namespace {

using namespace std::chrono_literals;

struct Model {
    PointCloud cloud;
    std::shared_ptr<const CameraModel> camera;
};

const Model& model() {
    static const Model m = [] {
        Model s;
        s.cloud = prepare_model_from_mesh(load_anatomy_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"))).cloud;
        s.camera = load_camera(test::bundled_data("ahat/ahat_lut_sttar.npy"));
        return s;
    }();
    return m;
}

/// A frame with no valid depth: the pipeline answers at once (too few points).
Frame empty_frame(std::uint64_t sequence) {
    Frame f = Frame::blank();
    f.sequence = sequence;
    f.host_ticks = 1'000'000 + static_cast<std::int64_t>(sequence) * 222'222;
    return f;
}

/// Hands over a scripted list of batches, one per take().
struct ScriptedSource : FrameSource {
    std::vector<std::vector<SourceItem>> batches;
    bool is_live = true;
    std::size_t next = 0;
    SourceBatch take(std::chrono::milliseconds) override {
        SourceBatch b;
        if (next < batches.size()) b.items = std::move(batches[next++]);
        b.ended = next >= batches.size() && b.items.empty();
        return b;
    }
    bool live() const override { return is_live; }
};

/// Records what it was given; `delay` makes it a slow sink.
struct Recorder : SessionSink {
    std::chrono::milliseconds delay{0};
    std::mutex mutex;
    std::vector<std::uint64_t> frames;  ///< sequences of processed frames
    std::vector<std::uint64_t> dropped;
    std::vector<std::string> log;       ///< "event:…", "status:…", "frame:N", "close"
    void on_event(const SessionEvent& e, std::uint64_t) override {
        std::lock_guard lock(mutex);
        log.push_back("event:" + event_to_json(e).at("type").get<std::string>());
    }
    void on_frame(const SessionFrame& f) override {
        std::this_thread::sleep_for(delay);
        std::lock_guard lock(mutex);
        (f.result ? frames : dropped).push_back(f.frame->sequence);
        log.push_back("frame:" + std::to_string(f.frame->sequence));
    }
    void on_status(const StatusEvent& s, std::uint64_t) override {
        std::lock_guard lock(mutex);
        log.push_back("status:" + nlohmann::json::parse(status_to_json(s)).at("event").get<std::string>());
    }
    void on_close() override {
        std::lock_guard lock(mutex);
        log.push_back("close");
    }
};

std::vector<std::vector<SourceItem>> one_frame_per_batch(int n) {
    std::vector<std::vector<SourceItem>> out;
    out.push_back({SourceEvent{SessionStart{}, 1}});
    for (int i = 0; i < n; ++i) out.push_back({SourceFrame{empty_frame(static_cast<std::uint64_t>(i)), Clock::now(), 1}});
    return out;
}

TEST(SessionCore, SlowSinkDropsWithALiveSourceAndTheOthersGetEveryFrame) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto slow = std::make_shared<Recorder>();
    slow->delay = 30ms;
    auto fast = std::make_shared<Recorder>();
    core.add_sink(slow, {"slow", 2});
    core.add_sink(fast, {"fast", 1000});
    ScriptedSource source;
    source.batches = one_frame_per_batch(40);
    core.run(source);
    EXPECT_EQ(fast->frames.size(), 40u);  // every frame processed: the slow sink held nothing up
    EXPECT_EQ(core.lifetime_counts().frames_processed, 40u);
    const auto counts = core.sink_counts();
    EXPECT_GT(counts[0].frames_dropped, 0u) << "a 30 ms sink cannot take 40 frames at once";
    EXPECT_EQ(counts[0].frames_delivered + counts[0].frames_dropped, 40u);
    EXPECT_EQ(slow->frames.size(), counts[0].frames_delivered);
    EXPECT_EQ(counts[1].frames_dropped, 0u);
    EXPECT_EQ(slow->log.back(), "close");
}

TEST(SessionCore, ARecordingSourceWaitsForSlowSinksAndLosesNothing) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto slow = std::make_shared<Recorder>();
    slow->delay = 5ms;
    core.add_sink(slow, {"slow", 1});
    ScriptedSource source;
    source.is_live = false;
    source.batches = one_frame_per_batch(30);
    core.run(source);
    EXPECT_EQ(slow->frames.size(), 30u);
    EXPECT_EQ(core.sink_counts()[0].frames_dropped, 0u);
}

TEST(SessionCore, OfQueuedFramesALiveSourceProcessesTheNewestAndPassesTheRestOnAsDropped) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto rec = std::make_shared<Recorder>();
    core.add_sink(rec, {"rec", 100});
    ScriptedSource source;
    std::vector<SourceItem> batch = {SourceEvent{SessionStart{}, 1}};
    for (int i = 0; i < 5; ++i) batch.emplace_back(SourceFrame{empty_frame(static_cast<std::uint64_t>(i)), Clock::now(), 1});
    source.batches = {batch};
    core.run(source);
    EXPECT_EQ(rec->frames, std::vector<std::uint64_t>({4}));
    EXPECT_EQ(rec->dropped, std::vector<std::uint64_t>({0, 1, 2, 3}));  // still handed on, for the recording
    EXPECT_EQ(core.lifetime_counts().frames_dropped, 4u);
}

TEST(SessionCore, SinksSeeEventsStatusAndFramesInOrderAndCountsStartOverPerSession) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto rec = std::make_shared<Recorder>();
    core.add_sink(rec, {"rec", 100});
    ScriptedSource source;
    source.is_live = false;
    source.batches = {{SourceEvent{SessionStart{}, 1}, SourceEvent{RoiMessage{SphereRegion{Vec3(0, 0, 500), 80}}, 1}},
                      {SourceFrame{empty_frame(0), Clock::now(), 1}},
                      {SourceEvent{CommandMessage{Command::pause}, 1}},
                      {SourceFrame{empty_frame(1), Clock::now(), 1}},
                      {SourceEvent{SessionStart{}, 2}},
                      {SourceFrame{empty_frame(2), Clock::now(), 2}}};
    core.run(source);
    const std::vector<std::string> expected = {"event:session_start", "event:roi", "status:roi_set", "frame:0",
                                               "event:command", "status:command", "frame:1",
                                               "event:session_start", "frame:2", "close"};
    EXPECT_EQ(rec->log, expected);
    EXPECT_EQ(core.counts().frames_processed, 1u);  // the second session's only frame
    EXPECT_EQ(core.lifetime_counts().frames_processed, 3u);
}

TEST(SessionCore, AFramesOwnStatusFollowsItAndEveryTrackingFrameIsCountedOnce) {
    // The simulator as the source: a registering first frame, then tracking.
    const TriangleMesh mesh = load_anatomy_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
    sim::Scenario sc = sim::make_scenario(mesh);
    sc.frames = 3;
    const sim::Simulator simulator(mesh, *model().camera, sc);
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto rec = std::make_shared<Recorder>();
    core.add_sink(rec, {"rec", 100});
    sim::SimulatorSource source(simulator, model().cloud, model().camera);
    core.run(source);
    const auto at = [&](const std::string& what) { return std::find(rec->log.begin(), rec->log.end(), what) - rec->log.begin(); };
    ASSERT_LT(at("status:registered"), static_cast<long>(rec->log.size())) << "frame 0 registers";
    EXPECT_LT(at("frame:0"), at("status:registered")) << "the POSE goes before the STATUS about it";
    EXPECT_LT(at("frame:0"), at("status:state"));
    EXPECT_LT(at("status:correction_applied"), at("status:registered")) << "fitted on frame 0, before it registered";
    EXPECT_EQ(rec->frames, std::vector<std::uint64_t>({0, 1, 2}));
}

TEST(SessionCore, AFailingSinkIsToldOnceAndTheOthersGoOn) {
    struct Throwing : SessionSink {
        void on_frame(const SessionFrame&) override { throw OutputError("disk full"); }
    };
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    core.add_sink(std::make_shared<Throwing>(), {"poses", 4});
    auto rec = std::make_shared<Recorder>();
    core.add_sink(rec, {"rec", 100});
    ScriptedSource source;
    source.is_live = false;
    source.batches = one_frame_per_batch(6);
    core.run(source);
    EXPECT_EQ(rec->frames.size(), 6u);
    EXPECT_EQ(core.sink_counts()[0].failures, 6u);
    EXPECT_EQ(std::count(rec->log.begin(), rec->log.end(), "status:error"), 1);
}

TEST(SessionCore, AClockThatRunsBackwardsIsReportedOnce) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto rec = std::make_shared<Recorder>();
    core.add_sink(rec, {"rec", 100});
    ScriptedSource source;
    source.is_live = false;
    Frame a = empty_frame(0), b = empty_frame(1), c = empty_frame(2);
    b.host_ticks = a.host_ticks - 10;
    c.host_ticks = b.host_ticks - 10;
    source.batches = {{SourceEvent{SessionStart{}, 1}}, {SourceFrame{a, Clock::now(), 1}}, {SourceFrame{b, Clock::now(), 1}},
                      {SourceFrame{c, Clock::now(), 1}}};
    core.run(source);
    EXPECT_EQ(std::count(rec->log.begin(), rec->log.end(), "status:error"), 1);
}

TEST(SessionCore, AFailingRecordingStopsRecordingNotTracking) {
    TrackingPipeline pipeline(model().cloud, model().camera);
    SessionCore core(pipeline);
    auto rec = std::make_shared<Recorder>();
    // Unwritable from the start is refused at once (RecordingSink tests); here the disk goes
    // away after the start: the recording's path turns into a directory it cannot write.
    EXPECT_THROW(RecordingSink("/nonexistent-dir/x.ereg"), OutputError);
    const test::TempDir dir;
    auto recording = std::make_shared<RecordingSink>(dir / "x.ereg", "{}", [&core](StatusEvent e) { core.report(std::move(e)); });
    std::filesystem::remove(dir / "x.ereg");
    std::filesystem::create_directory(dir / "x.ereg");
    core.add_sink(recording, {"recording", 8});
    core.add_sink(rec, {"rec", 100});
    ScriptedSource source;
    source.is_live = false;
    source.batches = one_frame_per_batch(5);
    core.run(source);
    EXPECT_EQ(rec->frames.size(), 5u);
    EXPECT_EQ(std::count(rec->log.begin(), rec->log.end(), "status:error"), 1) << "told once";
}

TEST(StatusJson, EveryEventHasItsNameAndFields) {
    using nlohmann::json;
    StatusTick t;
    t.frames_received = 10;
    t.frames_dropped = 2;
    t.frames_overflowed = 1;
    const json tick = json::parse(status_to_json(t));
    EXPECT_EQ(tick["event"], "status");
    EXPECT_EQ(tick["dropped_frames"], 3);
    EXPECT_EQ(tick["overflowed_frames"], 1);
    EXPECT_EQ(tick["state"], "SEARCHING");
    const json st = json::parse(status_to_json(StateChanged{TrackingState::tracking, TrackingState::lost, PoseReason::low_support, 7}));
    EXPECT_EQ(st["event"], "state");
    EXPECT_EQ(st["from"], "TRACKING");
    EXPECT_EQ(st["state"], "LOST");
    EXPECT_EQ(st["reason"], "low_support");
    const json reg = json::parse(status_to_json(Registered{123.5, 9, 0.7}));
    EXPECT_EQ(reg["registration_ms"], 123.5);
    // A client's bytes in a message cannot break the JSON (or a log line).
    const std::string bad = status_to_json(SessionError{"a\nb \xff"});
    EXPECT_EQ(bad.find('\n'), std::string::npos);
    EXPECT_TRUE(json::accept(bad));
}

TEST(EventsFile, EveryEventRoundTripsAndUnknownKeysAreRefused) {
    ToolPointsMessage tp;
    tp.points_mm = {{1, 2, 3}, {4, 5, 6}};
    tp.frame = RegionFrame::world;
    Pose T = Pose::Identity();
    T.translation() = Vec3(1, 2, 3);
    const std::vector<SessionEvent> events = {SessionStart{nullptr, T, "", ""}, RoiMessage{SphereRegion{Vec3(1, 2, 3), 40}, RegionFrame::world},
                                              RoiMessage{BoxRegion{T, Vec3(10, 20, 30)}, RegionFrame::camera}, tp,
                                              CommandMessage{Command::resume}};
    for (const auto& e : events) {
        const auto j = event_to_json(e);
        EXPECT_EQ(event_to_json(event_from_json(j)), j);
    }
    EXPECT_TRUE(std::holds_alternative<SessionEnd>(event_from_json(event_to_json(SessionEnd{}))));
    auto j = event_to_json(CommandMessage{Command::reset});
    j["comand"] = "typo";
    EXPECT_THROW((void)event_from_json(j), std::invalid_argument);
}

TEST(JsonCodec, PosesInEveryShapeAndRigidOnly) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.3, Vec3(0, 0, 1)).toRotationMatrix();
    T.translation() = Vec3(10, -20, 30);
    EXPECT_LT((pose_from_json(pose_to_json(T), "T").matrix() - T.matrix()).norm(), 1e-15);
    nlohmann::json twelve = nlohmann::json::array();
    for (int i = 0; i < 12; ++i) twelve.push_back(T.matrix()(i / 4, i % 4));
    EXPECT_LT((pose_from_json(twelve, "T").matrix() - T.matrix()).norm(), 1e-15);
    const nlohmann::json hand = {{"translation_mm", {10, -20, 30}}, {"rotation_deg", {0, 0, 0.3 * 180 / M_PI}}};
    EXPECT_LT((pose_from_json(hand, "T").matrix() - T.matrix()).norm(), 1e-12);
    nlohmann::json scaled = pose_to_json(T);
    scaled[0] = 2.0;
    EXPECT_THROW((void)pose_from_json(scaled, "T"), std::invalid_argument);
    // The older region spelling still loads; an unknown key does not.
    const Region r = region_from_json({{"type", "box"}, {"T_camera_box", pose_to_json(T)}, {"half_extent_mm", {1, 2, 3}}}, "region");
    ASSERT_TRUE(std::holds_alternative<BoxRegion>(r));
    EXPECT_THROW((void)region_from_json({{"shape", "sphere"}, {"center_mm", {0, 0, 0}}, {"radius_mm", 5}, {"radius", 6}}, "region"),
                 std::invalid_argument);
}

}  // namespace
}  // namespace easyreg::session
