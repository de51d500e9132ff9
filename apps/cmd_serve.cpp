// easyreg serve --model MODEL: the server a tethered HoloLens 2 streams AHAT frames to; it
// registers the anatomy, tracks it every frame and streams poses back (docs/protocol.md).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_common.hpp"
#include "token_options.hpp"
#include "igtl_options.hpp"
#include "view_options.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/net/hl2ss_source.hpp"
#include "easyreg/net/log_sink.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/net/session_config.hpp"
#include "easyreg/session/recording_sink.hpp"

namespace easyreg::cli {
namespace {

struct ServeArgs {
    std::string model, bind = "127.0.0.1", token, camera, correction, record, config;
    TokenArgs token_args;
    bool overwrite = false;
    int port = 9100;
    double max_seconds = 0.0;
    IgtlArgs igtl;
    ViewArgs view;
    std::string hl2ss, hl2ss_calibration;
    int hl2ss_port = 3804, hl2ss_divisor = 1;
};

/// Said last, so it is the line an operator sees: the recording they asked for is incomplete.
int recording_outcome(const session::RecordingSink* recorder, const std::string& path, int rc) {
    if (!recorder) return rc;
    if (const auto why = recorder->failure(); !why.empty()) {
        spdlog::error("recording {} FAILED: {}; the frames after it were not recorded", path, why);
        return rc == kOk ? kOutputError : rc;
    }
    spdlog::info("recording {} closed: {} frames", path, recorder->frames_recorded());
    return rc;
}

/// `serve --hl2ss HOST`: the headset's stock hl2ss app as the source (docs/hl2ss.md); the
/// protocol port serves viewers only (a display app on the headset).
int run_hl2ss(const ServeArgs& a, session::SessionCore& core, const session::RecordingSink* recorder,
              net::ServerConfig sc) {
    sc.accept_headsets = false;
    sc.frame_source = "hl2ss at " + a.hl2ss + ":" + std::to_string(a.hl2ss_port);
    std::unique_ptr<net::Server> viewers;
    try {
        viewers = std::make_unique<net::Server>(sc, core);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    net::Hl2ssParams p;
    p.host = a.hl2ss;
    p.port = a.hl2ss_port;
    p.divisor = a.hl2ss_divisor;
    p.calibration_dir = a.hl2ss_calibration;
    net::Hl2ssSource source(p, [](int level, const std::string& text) {
        if (level > 0) spdlog::warn("{}", text);
        else spdlog::info("{}", text);
    });
    try {
        source.start();
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    install_stop_signals();
    viewers->start();
    std::thread processing([&] { core.run(source); });
    spdlog::info("taking AHAT frames from hl2ss at {}:{}{}; viewers on {}:{}", a.hl2ss, a.hl2ss_port,
                 a.record.empty() ? "" : ", recording to " + a.record, a.bind, viewers->port());
    wait_for_stop(a.max_seconds);
    spdlog::info("shutting down");
    viewers->stop();
    source.stop();
    processing.join();
    const auto c = source.counts();
    const auto k = core.lifetime_counts();
    spdlog::info("hl2ss: {} connections, {} reconnects, {} packets ({} without a rig pose); processed {}, dropped {} "
                 "(+{} overflowed)", c.connections, c.reconnects, c.packets, c.without_pose, k.frames_processed,
                 k.frames_dropped, k.frames_overflowed);
    return recording_outcome(recorder, a.record, kOk);
}

void log_snapshots(const Views& views, const std::string& dir) {
    if (views.snapshots) spdlog::info("snapshots: {} pictures in {}", views.snapshots->written(), dir);
}

int run_serve(ServeArgs a) {
    a.token = resolve_token(a.token_args, true);
    net::SessionConfig config;
    if (!a.config.empty()) apply_config_file(a.config, config);
    const PointCloud model = load_model_cloud(a.model);
    std::shared_ptr<const CameraModel> camera = load_camera_or_default(a.camera);
    spdlog::info("model {}: {} points; building features and search structures", a.model, model.size());
    TrackingPipeline pipeline(model, camera, config.pipeline);
    if (!a.correction.empty()) {
        pipeline.set_correction(load_depth_correction(a.correction));
        spdlog::info("depth correction {} applies to its region", a.correction);
    }
    session::SessionCore core(pipeline, {config.server.status_interval_s});
    core.add_sink(std::make_shared<net::LogSink>(), {"log", 4});
    std::shared_ptr<session::RecordingSink> recorder;
    if (!a.record.empty()) {
        const nlohmann::json meta = {{"source", "easyreg serve " EASYREG_VERSION_STRING},
                                     {"model", std::filesystem::path(a.model).filename().string()},
                                     {"correction", a.correction}};
        recorder = std::make_shared<session::RecordingSink>(
            a.record, dump_json(meta),
            [&core](session::StatusEvent e) { core.report(std::move(e)); }, a.overwrite);
        // About 6 s of frames (1 MB each) may wait for a slow disk before the oldest is lost.
        core.add_sink(recorder, {"recording", 256});
    }

    const auto igtl_sink = attach_igtl(core, a.igtl, model);
    const Views views = attach_views(core, a.view, model, a.token, "serve", std::filesystem::path(a.model).filename().string());
    net::ServerConfig& sc = config.server;
    sc.bind = a.bind;
    sc.port = a.port;
    sc.token = a.token;
    sc.model_name = std::filesystem::path(a.model).filename().string();
    sc.model_points = static_cast<std::uint32_t>(model.size());
    sc.camera_width = camera->width();
    sc.camera_height = camera->height();
    sc.camera_is_bundled = a.camera.empty();
    if (!a.hl2ss.empty()) {
        const int rc = run_hl2ss(a, core, recorder.get(), sc);
        log_snapshots(views, a.view.snapshots);
        return rc;
    }
    std::unique_ptr<net::Server> server;
    try {
        server = std::make_unique<net::Server>(sc, core);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    install_stop_signals();
    server->start();
    spdlog::info("listening on {}:{}{}{}", a.bind, server->port(), a.token.empty() ? "" : " (token required)",
                 a.record.empty() ? "" : ", recording to " + a.record);
    wait_for_stop(a.max_seconds);
    spdlog::info("shutting down");
    server->stop();
    const auto s = server->stats();
    spdlog::info("frames received {}, processed {}, dropped {} (+{} overflowed), sessions {}, protocol errors {}, timeouts {}",
                 s.frames_received, s.frames_processed, s.frames_dropped, s.frames_overflowed, s.sessions, s.protocol_errors,
                 s.timeouts);
    for (const auto& c : core.sink_counts())
        if (c.frames_dropped > 0 || c.failures > 0)
            spdlog::warn("sink {}: {} frames delivered, {} dropped (it fell behind), {} failures", c.name, c.frames_delivered,
                         c.frames_dropped, c.failures);
    log_snapshots(views, a.view.snapshots);
    return recording_outcome(recorder.get(), a.record, kOk);
}

}  // namespace

void register_serve(CLI::App& app) {
    auto args = std::make_shared<ServeArgs>();
    auto* cmd = app.add_subcommand("serve", "Serve a tethered HoloLens 2: register the model in its AHAT frames, track it "
                                            "every frame, stream poses back (docs/protocol.md)");
    cmd->add_option("--model", args->model, "prepared model (PLY with normals) or a mesh (.stl .ply .obj), mm")
        ->required()->check(CLI::ExistingFile);
    cmd->add_option("--bind", args->bind, "address to listen on; beyond loopback a --token is required")->capture_default_str();
    cmd->add_option("--port", args->port, "TCP port for headsets and viewers (with --hl2ss: viewers only)")
        ->capture_default_str()->check(CLI::Range(0, 65535));
    add_token_options(*cmd, args->token_args, "shared secret the headset (and viewers, the web view) must send");
    cmd->add_option("--camera", args->camera, "camera model (.npy table, .json, .ecam, .yaml); default: the bundled AHAT "
                                              "table (a headset's HELLO may send its own)")->check(CLI::ExistingFile);
    cmd->add_option("--correction", args->correction, "region depth correction (calibrate depth-correction -o)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--record", args->record, "record every frame received (and the session's events) to this .ereg; "
                                              "an existing recording is never replaced unless --overwrite");
    cmd->add_flag("--overwrite", args->overwrite, "with --record: replace an existing recording of that name");
    cmd->add_option("--config", args->config, "JSON overriding pipeline, gate and server settings (docs/cli.md)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--max-seconds", args->max_seconds, "stop after this long (0: until SIGINT/SIGTERM)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    add_igtl_options(*cmd, args->igtl);
    add_view_options(*cmd, args->view);
    cmd->add_option("--hl2ss", args->hl2ss, "take AHAT frames from the stock hl2ss app on the headset at this address, "
                                           "instead of listening for our protocol (docs/hl2ss.md)");
    cmd->add_option("--hl2ss-port", args->hl2ss_port, "hl2ss's RM Depth AHAT port")->capture_default_str()
        ->check(CLI::Range(1, 65535));
    cmd->add_option("--hl2ss-divisor", args->hl2ss_divisor, "every N-th sensor frame (45/N fps; bandwidth in docs/hl2ss.md)")
        ->capture_default_str()->check(CLI::Range(1, 255));
    cmd->add_option("--hl2ss-calibration", args->hl2ss_calibration, "the device's calibration folder in hl2ss's layout: "
                                                                    "read if there, else fetched once and written there "
                                                                    "(default hl2ss-calibration-HOST)");
    cmd->callback([args] { run_guarded("serve", [&] { return run_serve(*args); }); });
}

}  // namespace easyreg::cli
