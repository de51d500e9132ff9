// The C# client library (clients/csharp/EasyReg.Client), compiled by Debian's Mono and run
// against a real server over loopback: as a headset it streams a `simulate -o` recording and
// is scored against the recording's ground truth beside `simulate --connect` on the same
// frames; as a viewer it receives every POSE the headset gets; its display-rate pose follows a
// moving anatomy between 45 Hz frames; its events name wrong tokens, busy servers and shutdown.
// The library's own checks (Unity conversion against hand-worked matrices, the codec, the
// predictor) run as `selftest`.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/core/stats.hpp"
#include "easyreg/core/ticks.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/sim/scenario.hpp"
#include "server_harness.hpp"

namespace easyreg::net {
namespace {

const std::string kMono = EASYREG_MONO;
const std::string kTests = EASYREG_CSHARP_TESTS_EXE;

std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

struct Ran {
    int exit_code = -1;
    std::string out;
};

/// Runs a command to its end, stdout captured (stderr goes to the test log).
Ran run(const std::string& command) {
    Ran r;
    FILE* f = ::popen(command.c_str(), "r");
    if (!f) return r;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, f)) r.out += buf;
    const int status = ::pclose(f);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

/// A command running beside the test whose stdout is read line by line.
struct Background {
    explicit Background(const std::string& command) : f(::popen(command.c_str(), "r")) {}
    ~Background() { finish(); }
    /// Lines until one starts with `prefix` (true) or the process ends (false).
    bool wait_for(const std::string& prefix) {
        char buf[4096];
        while (f && std::fgets(buf, sizeof buf, f)) {
            lines.emplace_back(buf);
            if (lines.back().rfind(prefix, 0) == 0) return true;
        }
        return false;
    }
    int finish() {
        if (!f) return exit_code;
        wait_for("\x01never");
        const int status = ::pclose(f);
        f = nullptr;
        exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return exit_code;
    }
    bool said(const std::string& prefix) const {
        return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.rfind(prefix, 0) == 0; });
    }
    FILE* f;
    std::vector<std::string> lines;
    int exit_code = -1;
};

std::string csharp(const std::string& args) { return kMono + " " + q(kTests) + " " + args; }
std::string easyreg(const std::string& args) { return q(EASYREG_BINARY) + " " + args; }

std::vector<nlohmann::json> read_lines(const std::filesystem::path& p) {
    std::vector<nlohmann::json> out;
    std::ifstream in(p);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) out.push_back(nlohmann::json::parse(line));
    return out;
}

std::string spine() { return q(test::bundled_data("spine_lumbar_L1-L5_vhm.ply")); }

/// `simulate -o` with the simulated user's region and tool points beside it.
void simulate(const std::filesystem::path& rec, const std::filesystem::path& inputs, const std::string& extra) {
    const Ran r = run(easyreg("simulate --model " + spine() + " -o " + q(rec) + " --user-inputs " + q(inputs) + " " + extra +
                              " 2>&1"));
    ASSERT_EQ(r.exit_code, 0) << r.out;
}

/// The C# headset's POSEs scored against the recording's ground truth, the way
/// `simulate --connect` scores its own.
nlohmann::json score(const std::filesystem::path& rec, const std::vector<nlohmann::json>& lines) {
    RecordingReader reader(rec);
    std::vector<session::FrameOutcome> frames;
    std::int64_t t0 = 0;
    while (auto f = reader.next()) {
        session::FrameOutcome o;
        o.sequence = f->frame.sequence;
        if (frames.empty()) t0 = f->frame.host_ticks;
        o.t_s = ticks_to_seconds(f->frame.host_ticks - t0);
        o.T_camera_model_truth = f->T_camera_model_truth;
        frames.push_back(o);
    }
    for (const auto& j : lines) {
        if (!j.contains("frame_sequence")) continue;
        const auto seq = j["frame_sequence"].get<std::uint64_t>();
        if (seq >= frames.size()) continue;
        auto& o = frames[seq];
        const auto flags = j["flags"].get<unsigned>();
        o.answered = true;
        o.state = static_cast<TrackingState>(j["state"].get<int>());
        o.reason = static_cast<PoseReason>(j["reason"].get<int>());
        o.pose_valid = flags & pose_flags::kPoseValid;
        o.registered = flags & pose_flags::kRegistered;
        o.catch_up = flags & pose_flags::kCatchUp;
        o.T_camera_model = pose_from_json(j["T_camera_model"], "T_camera_model");
    }
    session::ReportContext ctx;
    ctx.model_centre = bounding_box(shared().model.points).center();
    return session::report_to_json(session::score_session(frames, ctx));
}

TEST(CSharpClient, SelfTestPasses) {
    const Ran r = run(csharp("selftest 2>&1"));
    EXPECT_EQ(r.exit_code, 0) << r.out;
    EXPECT_NE(r.out.find("PASS unity"), std::string::npos) << r.out;
}

TEST(CSharpClient, StreamsARecordingAsAccurateAsTheSimulatedHeadset) {
    test::TempDir dir;
    const auto rec = dir.path() / "spine.ereg", inputs = dir.path() / "spine.inputs.jsonl", poses = dir.path() / "poses.jsonl";
    simulate(rec, inputs, "--frames 90");
    nlohmann::json cs, reference;
    {
        Harness h;
        const Ran r = run(csharp("stream --host 127.0.0.1 --port " + std::to_string(h.server->port()) + " --recording " +
                                 q(rec) + " --events " + q(inputs) + " --poses " + q(poses)));
        ASSERT_EQ(r.exit_code, 0) << r.out;
        cs = score(rec, read_lines(poses));
    }
    {
        Harness h;
        const auto report = dir.path() / "simulate.json";
        const Ran r = run(easyreg("simulate --model " + spine() + " --frames 90 --connect 127.0.0.1:" +
                                  std::to_string(h.server->port()) + " --json " + q(report)));
        ASSERT_EQ(r.exit_code, 0) << r.out;
        std::ifstream in(report);
        reference = nlohmann::json::parse(in);
    }
    const auto& t = cs["tracking"];
    const auto& u = reference["tracking"];
    RecordProperty("csharp_median_mm", std::to_string(t["translation_error_mm"]["median"].get<double>()));
    RecordProperty("simulate_median_mm", std::to_string(u["translation_error_mm"]["median"].get<double>()));
    std::cout << "tracking error median: C# client " << t["translation_error_mm"]["median"] << " mm / "
              << t["rotation_error_deg"]["median"] << " deg over " << t["tracked_frames"] << " frames; simulate --connect "
              << u["translation_error_mm"]["median"] << " mm / " << u["rotation_error_deg"]["median"] << " deg over "
              << u["tracked_frames"] << " frames\n";
    // Both real time: a late wake-up may let either register on the next frame instead.
    EXPECT_NEAR(cs["registration"]["first_tracking_frame"].get<int>(), reference["registration"]["first_tracking_frame"].get<int>(), 2)
        << cs.dump(2);
    EXPECT_GE(t["tracked_frames"].get<int>(), u["tracked_frames"].get<int>() - 3) << cs.dump(2);
    EXPECT_EQ(t["wrong_but_tracking"].get<int>(), 0);
    // The same frames, ROI and tool points through another client: the same accuracy.
    EXPECT_NEAR(t["translation_error_mm"]["median"].get<double>(), u["translation_error_mm"]["median"].get<double>(), 0.1)
        << cs.dump(2) << "\nsimulate --connect:\n" << reference.dump(2);
    EXPECT_NEAR(t["rotation_error_deg"]["median"].get<double>(), u["rotation_error_deg"]["median"].get<double>(), 0.05);
    EXPECT_LT(t["translation_error_mm"]["median"].get<double>(), 1.0);
}

TEST(CSharpClient, ViewerReceivesEveryPoseTheHeadsetGets) {
    test::TempDir dir;
    const auto out = dir.path() / "viewer.jsonl";
    ServerConfig config = fast_config();
    config.idle_timeout_s = 10.0;  // the library PINGs every 2 s, as against a default server
    auto h = std::make_unique<Harness>(config);
    Background viewer(csharp("viewer --host 127.0.0.1 --port " + std::to_string(h->server->port()) + " --out " + q(out) +
                             " --seconds 30"));
    ASSERT_TRUE(viewer.wait_for("welcome"));
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.sensor = sim::sensor_preset("classic");  // the client's prediction is tested, not the sensor
    sc.frames = 90;
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    SimulatedHeadsetOptions o;
    o.port = h->server->port();
    const SimulatedSession s = run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
    std::this_thread::sleep_for(300ms);
    h.reset();  // the server shuts down: the viewer is told and exits
    EXPECT_EQ(viewer.finish(), 0);
    std::vector<nlohmann::json> poses;
    for (auto& j : read_lines(out))
        if (j.contains("frame_sequence")) poses.push_back(std::move(j));
    std::vector<std::uint64_t> headset;
    for (const auto& f : s.frames)
        if (f.answered) headset.push_back(f.sequence);
    ASSERT_GE(headset.size(), 80u);
    // Every POSE the headset got, in order and equal (the viewers' deeper queue may hold a
    // catch-up POSE the headset's dropped under load).
    std::size_t i = 0;
    for (const auto& p : poses)
        if (i < headset.size() && p["frame_sequence"].get<std::uint64_t>() == headset[i]) {
            const auto& f = s.frames[headset[i++]];
            EXPECT_EQ(p["state"].get<int>(), static_cast<int>(f.state));
            EXPECT_TRUE(pose_from_json(p["T_camera_model"], "pose").isApprox(f.T_camera_model, 1e-12));
        }
    EXPECT_EQ(i, headset.size()) << poses.size() << " viewer POSEs";
}

/// Translation error at the model's centre (mm) and rotation error (deg) of `T` against `truth`.
std::pair<double, double> pose_error(const Pose& T, const Pose& truth) {
    const Vec3 c = bounding_box(shared().model.points).center();
    return {(T * c - truth * c).norm(), rotation_angle_deg(T.linear() * truth.linear().transpose())};
}

TEST(CSharpClient, DisplayRatePoseFollowsTheMovingAnatomyBetweenFrames) {
    test::TempDir dir;
    const auto rec = dir.path() / "moving.ereg", inputs = dir.path() / "moving.inputs.jsonl";
    const auto poses = dir.path() / "poses.jsonl", display = dir.path() / "display.jsonl";
    const auto scenario_file = test::bundled_data("scenarios/moving.json");
    // The classic sensor model: the display pose's prediction is tested, not the sensor.
    simulate(rec, inputs, "--scenario " + q(scenario_file) + " --frames 180 --sensor classic");
    {
        Harness h;
        const Ran r = run(csharp("stream --host 127.0.0.1 --port " + std::to_string(h.server->port()) + " --recording " +
                                 q(rec) + " --events " + q(inputs) + " --poses " + q(poses) + " --display " + q(display) +
                                 " --display-hz 60"));
        ASSERT_EQ(r.exit_code, 0) << r.out;
    }
    std::ifstream in(scenario_file);
    std::stringstream text;
    text << in.rdbuf();
    const sim::Scenario sc = sim::parse_scenario_json(text.str(), shared().mesh);
    const auto truth_at = [&](std::int64_t ticks) { return sc.T_world_model(ticks_to_seconds(ticks - sc.start_ticks)); };

    // What the renderer would show, and what it would show holding the newest POSE instead.
    std::vector<std::pair<std::int64_t, Pose>> received;  // (arrival, T_world_model) of valid POSEs
    for (const auto& j : read_lines(poses))
        if (j.contains("frame_sequence") && (j["flags"].get<unsigned>() & pose_flags::kWorldPose) &&
            (j["flags"].get<unsigned>() & pose_flags::kPoseValid))
            received.emplace_back(j["received_host_ticks"].get<std::int64_t>(), pose_from_json(j["T_world_model"], "pose"));
    std::vector<double> predicted_mm, predicted_deg, held_mm;
    std::size_t ticks = 0, stale = 0;
    for (const auto& j : read_lines(display)) {
        ++ticks;
        if (!j["has_pose"].get<bool>()) continue;
        if (j["stale"].get<bool>()) {
            ++stale;
            continue;
        }
        ASSERT_TRUE(j["world"].get<bool>());
        const std::int64_t t = j["t_host_ticks"].get<std::int64_t>();
        const Pose truth = truth_at(t);
        const auto [mm, deg] = pose_error(pose_from_json(j["pose"], "pose"), truth);
        predicted_mm.push_back(mm);
        predicted_deg.push_back(deg);
        const auto newest = std::find_if(received.rbegin(), received.rend(), [&](const auto& r) { return r.first <= t; });
        if (newest != received.rend()) held_mm.push_back(pose_error(newest->second, truth).first);
    }
    ASSERT_GE(predicted_mm.size(), 150u) << ticks << " display ticks, " << stale << " stale";
    const double median_mm = median(predicted_mm), p95_mm = quantile(predicted_mm, 0.95);
    const double held_median_mm = median(held_mm);
    RecordProperty("display_median_mm", std::to_string(median_mm));
    RecordProperty("display_p95_mm", std::to_string(p95_mm));
    RecordProperty("held_median_mm", std::to_string(held_median_mm));
    std::cout << "display-rate pose vs ground truth: median " << median_mm << " mm, p95 " << p95_mm << " mm, median "
              << median(predicted_deg) << " deg; holding the newest POSE: median " << held_median_mm << " mm; " << stale
              << " of " << ticks << " ticks stale\n";
    // The bounds docs/protocol.md states for the display pose on this scenario.
    EXPECT_LT(median_mm, 1.0);
    EXPECT_LT(p95_mm, 2.0);
    EXPECT_LT(median_mm, 0.7 * held_median_mm) << "extrapolating is no better than holding the last pose";
}

TEST(CSharpClient, EventsNameWrongTokenBusyAndShutdown) {
    ServerConfig config = fast_config();
    config.token = "secret-token";
    config.idle_timeout_s = 10.0;  // the silent first headset must hold its slot while Mono starts
    auto h = std::make_unique<Harness>(config);
    const std::string at = "--host 127.0.0.1 --port " + std::to_string(h->server->port());
    {
        const Ran r = run(csharp("connect " + at + " --token wrong --seconds 5"));
        EXPECT_NE(r.out.find("error auth_failed"), std::string::npos) << r.out;
        EXPECT_NE(r.out.find("disconnected false"), std::string::npos) << r.out;
    }
    {
        Client first("127.0.0.1", h->server->port());
        ASSERT_NO_THROW(say_hello(first, hello("secret-token")));
        const Ran r = run(csharp("connect " + at + " --token secret-token --role headset --seconds 5"));
        EXPECT_NE(r.out.find("error busy"), std::string::npos) << r.out;
    }
    std::this_thread::sleep_for(200ms);  // the first headset's session is closed
    Background c(csharp("connect " + at + " --token secret-token --role headset --seconds 20"));
    ASSERT_TRUE(c.wait_for("welcome"));
    h.reset();
    c.finish();
    EXPECT_TRUE(c.said("error shutting_down")) << testing::PrintToString(c.lines);
    EXPECT_TRUE(c.said("disconnected")) << testing::PrintToString(c.lines);
}

}  // namespace
}  // namespace easyreg::net
