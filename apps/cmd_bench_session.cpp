// easyreg bench session: the whole product path in one process — `serve`'s server on a free
// loopback port and `simulate --connect`'s headset — run several times on a scenario, with
// the medians over the runs of every session-report figure that has a target (docs/benchmarks.md).
#include <spdlog/spdlog.h>

#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <unistd.h>
#include <iomanip>
#include <map>
#include <iostream>
#include <nlohmann/json.hpp>

#include "bench_common.hpp"
#include "bench_session_suite.hpp"
#include "cli_common.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/igtl/igtl_sink.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/net/hl2ss_source.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/core/ticks.hpp"
#include "easyreg/sim/hl2ss_emulator.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/view/web_view.hpp"
#include "easyreg/sim/scenario.hpp"
#include "easyreg/sim/scenario_suite.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct BenchSessionArgs {
    std::string model, scenario, json;
    int runs = 3, frames = -1;
    bool igtl_stress = false, hl2ss = false;
    int hl2ss_divisor = 1;
    int ui_port = -1;  ///< the web view on this port, to measure the path with a page open
    std::vector<std::string> meshes, suite_scenarios;  ///< --meshes: the suite instead
    std::string sensor;  ///< --sensor PRESET; empty: the scenario's
};

/// Scores what the session core made of an hl2ss stream: frames are matched to the scenario's
/// ground truth by their host ticks (the emulator stamps frame k with its own).
struct Hl2ssScore : session::SessionSink {
    explicit Hl2ssScore(const sim::Scenario& s) : sc(s) {}
    void on_frame(const session::SessionFrame& f) override {
        if (!f.result) return;
        std::lock_guard lock(mutex);
        session::FrameOutcome o = session::outcome_of(f);
        const double t = ticks_to_seconds(f.result->host_ticks - sc.start_ticks);
        o.sequence = static_cast<std::uint64_t>(std::llround(t * sc.fps));
        o.t_s = t;
        o.T_camera_model_truth = sc.T_world_camera(t).inverse() * sc.T_world_model(t);
        if (!first) first = f.received;  // the first frame the source had
        o.answered_s = std::chrono::duration<double>(session::Clock::now() - *first).count();
        outcomes.push_back(o);
    }
    void on_status(const session::StatusEvent& s, std::uint64_t) override {
        std::lock_guard lock(mutex);
        if (const auto* r = std::get_if<session::Registered>(&s); r && !registration_ms) registration_ms = r->registration_ms;
    }
    const sim::Scenario& sc;
    std::mutex mutex;
    std::vector<session::FrameOutcome> outcomes;
    std::optional<double> registration_ms;
    std::optional<session::Clock::time_point> first;
};

/// One session through `serve --hl2ss`'s path: the emulator of hl2ss's AHAT server, the live
/// hl2ss source, the session core.
session::SessionReport hl2ss_run(const sim::Simulator& simulator, const CameraModel& camera, const PointCloud& model,
                                 const std::filesystem::path& calibration, int divisor) {
    std::shared_ptr<const CameraModel> table(&camera, [](const CameraModel*) {});
    TrackingPipeline pipeline(model, table);
    session::SessionCore core(pipeline);
    auto score = std::make_shared<Hl2ssScore>(simulator.scenario());
    core.add_sink(score, {"score", 1000});
    (void)sim::play_through_hl2ss(simulator, camera, core, divisor, calibration);
    const auto expected = static_cast<std::uint64_t>((simulator.scenario().frames + divisor - 1) / divisor);
    std::vector<session::FrameOutcome> all(static_cast<std::size_t>(expected));
    for (std::size_t i = 0; i < all.size(); ++i) all[i].sequence = i * static_cast<std::size_t>(divisor);
    for (const auto& o : score->outcomes)
        if (o.sequence / static_cast<std::uint64_t>(divisor) < all.size()) all[o.sequence / static_cast<std::uint64_t>(divisor)] = o;
    session::ReportContext ctx;
    ctx.model_centre = bounding_box(model.points).center();
    ctx.registration_ms = score->registration_ms;
    return session::score_session(all, ctx);
}

/// `--igtl-stress`: the OpenIGTLink sink with the clients that should not matter to tracking —
/// one that reads everything, one that never reads, one that leaves mid-message, and 20 that
/// connect at once (the cap is 16).
struct IgtlStress {
    std::shared_ptr<igtl::IgtlSink> sink;
    std::vector<net::detail::Fd> idle;
    std::thread reader;
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> bytes_read{0};

    IgtlStress(session::SessionCore& core, const PointCloud& model) {
        igtl::IgtlParams p;
        p.port = 0;
        sink = std::make_shared<igtl::IgtlSink>(p, model);
        core.add_sink(sink, {"openigtlink", 8});
        const int port = sink->port();
        auto reading = std::make_shared<net::detail::Fd>(net::detail::connect_tcp("127.0.0.1", port, std::chrono::seconds(2)));
        reader = std::thread([this, reading] {
            std::vector<std::uint8_t> buf(1 << 16);
            while (!stop) {
                pollfd pfd{reading->get(), POLLIN, 0};
                if (::poll(&pfd, 1, 100) <= 0) continue;
                const ssize_t n = ::recv(reading->get(), buf.data(), buf.size(), 0);
                if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) break;
                if (n > 0) bytes_read += static_cast<std::uint64_t>(n);
            }
        });
        idle.push_back(net::detail::connect_tcp("127.0.0.1", port, std::chrono::seconds(2)));  // never reads
        {
            // Takes the first bytes of the model POLYDATA, then leaves in the middle of it.
            net::detail::Fd leaver = net::detail::connect_tcp("127.0.0.1", port, std::chrono::seconds(2));
            pollfd pfd{leaver.get(), POLLIN, 0};
            std::uint8_t some[10];
            if (::poll(&pfd, 1, 2000) == 1) (void)::recv(leaver.get(), some, sizeof some, 0);
        }
        for (int i = 0; i < 20; ++i) idle.push_back(net::detail::connect_tcp("127.0.0.1", port, std::chrono::seconds(2)));
    }
    ~IgtlStress() {
        stop = true;
        if (reader.joinable()) reader.join();
    }
};

/// The figures with targets, from one session report (none → NaN).
std::map<std::string, double> key_figures(const session::SessionReport& r) {
    auto num = [](const auto& v) { return v ? static_cast<double>(*v) : std::nan(""); };
    std::map<std::string, double> k = {
        {"first_tracking_s", num(r.registration.first_tracking_s)},
        {"registration_ms", num(r.registration.time_ms)},
        {"latency_median_ms", num(r.latency_ms.median)},
        {"latency_p99_ms", num(r.latency_ms.p99)},
        {"translation_median_mm", num(r.translation_error_mm.median)},
        {"rotation_median_deg", num(r.rotation_error_deg.median)},
        {"translation_p95_mm", num(r.translation_error_mm.p95)},
        {"dropped_frames", static_cast<double>(r.frames_dropped)},
        {"lost_frames", static_cast<double>(r.lost_frames)},
        {"wrong_but_tracking", static_cast<double>(r.wrong_but_tracking)},
    };
    if (!r.occlusions.empty()) {
        k["lost_after_frames"] = num(r.occlusions[0].lost_after_frames);
        k["tracking_again_after_s"] = num(r.occlusions[0].tracking_again_after_s);
    }
    return k;
}

int run_bench_session(const BenchSessionArgs& a) {
    if (!a.meshes.empty()) return run_session_suite({a.meshes, a.suite_scenarios, a.runs, a.json, a.sensor});
    const TriangleMesh mesh = load_anatomy_mesh(a.model);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    std::shared_ptr<const CameraModel> camera = load_camera_or_default("");
    sim::Scenario sc;
    try {
        const auto bytes = read_file_bytes(a.scenario);
        sc = sim::parse_scenario_json(std::string(bytes.begin(), bytes.end()), mesh);
    } catch (const std::invalid_argument& e) {
        throw InputError(a.scenario + ": " + e.what());
    }
    if (a.frames > 0) sc.frames = a.frames;
    if (!a.sensor.empty()) sc.sensor = sim::sensor_preset(a.sensor);
    const sim::Simulator simulator(mesh, *camera, sc);

    if (a.hl2ss) {
        spdlog::set_level(spdlog::level::warn);
        const auto calibration = std::filesystem::temp_directory_path() / ("easyreg-bench-hl2ss-" + std::to_string(::getpid()));
        std::map<std::string, std::vector<double>> across;
        for (int run = 0; run < a.runs; ++run) {
            const auto report = hl2ss_run(simulator, *camera, model, calibration, a.hl2ss_divisor);
            std::cout << "run " << run + 1 << ":";
            for (const auto& [name, v] : key_figures(report)) {
                across[name].push_back(v);
                std::cout << " " << name << "=" << std::setprecision(4) << v;
            }
            std::cout << "\n";
        }
        std::error_code ec;
        std::filesystem::remove_all(calibration, ec);
        std::cout << "median over " << a.runs << " runs (serve --hl2ss path, divisor " << a.hl2ss_divisor << "):\n";
        for (const auto& [name, v] : across)
            std::cout << "  " << std::left << std::setw(24) << name << std::setprecision(4) << median(v) << "\n";
        return kOk;
    }
    TrackingPipeline pipeline(model, camera);
    session::SessionCore core(pipeline);
    net::ServerConfig config;
    config.port = 0;
    config.model_points = static_cast<std::uint32_t>(model.size());
    std::unique_ptr<IgtlStress> stress;
    if (a.igtl_stress) stress = std::make_unique<IgtlStress>(core, model);
    std::unique_ptr<view::WebView> web;
    if (a.ui_port >= 0) {
        view::WebViewConfig wc;
        wc.port = a.ui_port;
        wc.model_name = std::filesystem::path(a.model).filename().string();
        web = std::make_unique<view::WebView>(wc, core, model);
        web->start();
        std::cout << "web view on http://127.0.0.1:" << web->port() << "/" << std::endl;
    }
    net::Server server(config, core);
    server.start();
    spdlog::set_level(spdlog::level::warn);  // the server's status lines would drown the table

    nlohmann::json out = {{"scenario", std::filesystem::path(a.scenario).filename().string()},
                          {"model", std::filesystem::path(a.model).filename().string()},
                          {"frames", sc.frames}, {"runs", nlohmann::json::array()}};
    std::map<std::string, std::vector<double>> across;
    for (int run = 0; run < a.runs; ++run) {
        net::SimulatedHeadsetOptions o;
        o.port = server.port();
        o.seed = 7 + static_cast<std::uint64_t>(run);
        const auto s = net::run_simulated_headset(simulator, model, *camera, camera, o);
        const session::SessionReport report = session::score_session(s.frames, s.context);
        out["runs"].push_back(session::report_to_json(report));
        const auto k = key_figures(report);
        std::cout << "run " << run + 1 << ":";
        for (const auto& [name, v] : k) {
            across[name].push_back(v);
            std::cout << " " << name << "=" << std::setprecision(4) << v;
        }
        std::cout << "\n";
    }
    server.stop();
    if (stress) {
        const auto c = stress->sink->counts();
        std::cout << "OpenIGTLink: " << c.clients_accepted << " clients accepted, " << c.clients_refused << " refused, "
                  << c.messages_queued << " messages queued, " << c.messages_dropped << " dropped (clients that fell behind), "
                  << stress->bytes_read / 1024 << " KiB read by the reading client\n";
        out["igtl"] = {{"clients_accepted", c.clients_accepted}, {"clients_refused", c.clients_refused},
                       {"messages_queued", c.messages_queued}, {"messages_dropped", c.messages_dropped}};
    }
    nlohmann::json med;
    std::cout << "median over " << a.runs << " runs:\n";
    for (const auto& [name, v] : across) {
        med[name] = median(v);
        std::cout << "  " << std::left << std::setw(24) << name << std::setprecision(4) << median(v) << "\n";
    }
    out["median"] = med;
    if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    return kOk;
}

}  // namespace

void register_bench_session(CLI::App& bench) {
    auto args = std::make_shared<BenchSessionArgs>();
    args->model = (bundled_data_dir() / "spine_lumbar_L1-L5_vhm.ply").string();
    args->scenario = (bundled_data_dir() / "scenarios" / "moving.json").string();
    auto* cmd = bench.add_subcommand("session", "serve + a simulated headset over loopback, several runs: latency, "
                                                "accuracy, losses (docs/benchmarks.md, \"Session report\")");
    cmd->add_option("--model", args->model, "anatomy mesh in mm")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--scenario", args->scenario, "scenario JSON (docs/simulator.md)")->capture_default_str()
        ->check(CLI::ExistingFile);
    cmd->add_option("--runs", args->runs, "sessions to play")->capture_default_str()->check(CLI::Range(1, 100));
    add_sensor_option(cmd, &args->sensor);
    cmd->add_option("--frames", args->frames, "frames per session (overrides the scenario)")->check(CLI::Range(1, 1000000));
    cmd->add_option("--json", args->json, "write every run's report and the medians");
    cmd->add_option("--ui-port", args->ui_port, "also serve the web view (docs/visual-check.md) on this loopback port, to "
                                               "measure the served path with a page open")->check(CLI::Range(0, 65535));
    cmd->add_flag("--hl2ss", args->hl2ss, "the serve --hl2ss path instead: an emulated hl2ss AHAT server, the live hl2ss "
                                          "source (no region, no tool points: hl2ss carries none)");
    cmd->add_option("--hl2ss-divisor", args->hl2ss_divisor, "with --hl2ss: every N-th frame")->check(CLI::Range(1, 255));
    cmd->add_flag("--igtl-stress", args->igtl_stress, "also serve OpenIGTLink to a reading client, one that never reads, "
                                                      "one that leaves mid-message and 20 more at once");
    cmd->add_option("--meshes", args->meshes, "every anatomy in these folders or files through the served path over "
                                              "the scenario suite (static, moving, occlusion, distant, close): one "
                                              "row each against the targets, each run on a fresh draw of the "
                                              "sensor; exit 1 if a row misses one")
        ->check(CLI::ExistingPath);
    cmd->add_option("--suite-scenarios", args->suite_scenarios, "with --meshes: only these suite scenarios")
        ->check(CLI::IsMember(sim::suite_scenario_names()));
    cmd->callback([args] { run_guarded("bench session", [&] { return run_bench_session(*args); }); });
}

}  // namespace easyreg::cli
