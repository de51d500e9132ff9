// easyreg replay REC.ereg --model MODEL: a recording through the session core, the loop
// `serve` runs; a recording made by `serve --record` replays to the served poses.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <thread>

#include "cli_common.hpp"
#include "token_options.hpp"
#include "igtl_options.hpp"
#include "view_options.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/net/log_sink.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/net/session_config.hpp"
#include "easyreg/session/poses_sink.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/session/hl2ss_recording_source.hpp"
#include "easyreg/session/recording_source.hpp"
#include "easyreg/session/report.hpp"
#include "easyreg/session/session_core.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct ReplayArgs {
    std::string recording, model, json, poses, correction, config, hl2ss_calibration;
    std::vector<double> roi;
    bool realtime = false, all_frames = false;
    IgtlArgs igtl;
    ViewArgs view;
    int port = -1;  ///< viewers (display apps) on our protocol
    std::string bind = "127.0.0.1", token;
    TokenArgs token_args;
    double wait_for_viewer_s = 0.0;
};

/// With the web view the replay's last frame stays on the page (and its controls, for a
/// step back into nothing, say so) until the user ends it.
void keep_web_view_until_stopped(const Views& views) {
    if (!views.web) return;
    spdlog::info("the replay has ended; the web view stays on port {} until Ctrl-C", views.web->port());
    install_stop_signals();
    wait_for_stop();
}

/// `--port`: the protocol port for viewers only; the recording is the frame source.
std::unique_ptr<net::Server> start_viewer_server(const ReplayArgs& a, net::SessionConfig config, session::SessionCore& core,
                                                 const PointCloud& model) {
    if (a.port < 0) return nullptr;
    net::ServerConfig& sc = config.server;
    sc.bind = a.bind;
    sc.port = a.port;
    sc.token = a.token;
    sc.accept_headsets = false;
    sc.frame_source = "a replay of " + std::filesystem::path(a.recording).filename().string();
    sc.model_name = std::filesystem::path(a.model).filename().string();
    sc.model_points = static_cast<std::uint32_t>(model.size());
    std::unique_ptr<net::Server> server;
    try {
        server = std::make_unique<net::Server>(sc, core);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    server->start();
    spdlog::info("viewers on {}:{}{}", a.bind, server->port(), a.token.empty() ? "" : " (token required)");
    // A viewer that connects late misses the start: let it say HELLO first when asked to.
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.wait_for_viewer_s);
    while (server->viewers_connected() == 0 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return server;
}

int run_replay(ReplayArgs a) {
    a.token = resolve_token(a.token_args, true);
    net::SessionConfig config;
    if (!a.config.empty()) net::apply_config_file(a.config, config);
    if (!a.roi.empty() && (a.roi.size() != 4 || a.roi[3] <= 0)) throw UsageError("--roi takes X,Y,Z,RADIUS (camera frame, mm)");
    // Reviewing a recording in Slicer or a display app is watching it: paced by its own timestamps.
    const bool paced = a.realtime || a.igtl.enabled() || a.port >= 0 || a.view.web_enabled();
    // The web view's play/pause/step drive an .ereg replay.
    const auto playback = a.view.web_enabled() ? std::make_shared<session::PlaybackControl>() : nullptr;
    std::unique_ptr<session::FrameSource> source;
    std::shared_ptr<const CameraModel> camera;
    std::optional<Pose> T_rig_camera;
    session::RecordingSource* ereg = nullptr;
    if (hl2ss::looks_like_hl2ss_recording(a.recording)) {
        if (a.hl2ss_calibration.empty())
            throw UsageError(a.recording + " is an hl2ss recording: name the device's calibration folder with --hl2ss-calibration");
        auto h = std::make_unique<session::Hl2ssRecordingSource>(a.recording, a.hl2ss_calibration, paced);
        camera = h->calibration().camera;
        source = std::move(h);
    } else {
        auto r = std::make_unique<session::RecordingSource>(a.recording, session::RecordingSourceOptions{paced, a.all_frames, playback});
        camera = r->camera();
        T_rig_camera = r->T_rig_camera();
        ereg = r.get();
        source = std::move(r);
    }
    const PointCloud model = load_model_cloud(a.model);
    TrackingPipeline pipeline(model, camera, config.pipeline);
    if (T_rig_camera) pipeline.set_T_rig_camera(*T_rig_camera);
    if (!a.correction.empty()) pipeline.set_correction(load_depth_correction(a.correction));
    if (!a.roi.empty()) pipeline.set_region(SphereRegion{Vec3(a.roi[0], a.roi[1], a.roi[2]), a.roi[3]}, RegionFrame::camera);

    session::SessionCore core(pipeline);
    core.add_sink(std::make_shared<net::LogSink>(), {"log", 4});
    auto report = std::make_shared<session::ReportSink>();
    core.add_sink(report, {"report", 16});
    if (!a.poses.empty()) core.add_sink(std::make_shared<session::PosesJsonlSink>(a.poses), {"poses", 16});
    const auto igtl_sink = attach_igtl(core, a.igtl, model);
    const Views views = attach_views(core, a.view, model, a.token, "replay", std::filesystem::path(a.model).filename().string(),
                                     ereg ? playback : nullptr);
    const auto viewers = start_viewer_server(a, config, core, model);

    const auto t0 = std::chrono::steady_clock::now();
    core.run(*source);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (viewers) viewers->stop();
    keep_web_view_until_stopped(views);

    if (ereg && ereg->damage().any()) spdlog::warn("{}: {}", a.recording, ereg->damage().describe());
    for (const auto& c : core.sink_counts())
        if (c.failures > 0) throw OutputError("replay: the " + c.name + " output failed (" + std::to_string(c.failures) +
                                              " times; the first is in the log above)");
    const auto& c = pipeline.counters();
    std::cout << "replayed " << core.lifetime_counts().frames_processed << " frames in " << wall_s << " s ("
              << (ereg ? ereg->dropped_at_source() : 0) << " the server had dropped, skipped): tracked " << c.tracked
              << ", registrations " << c.registrations << " (" << c.registrations_failed << " failed), recoveries "
              << c.recoveries << "\n";
    if (!a.json.empty() || report->has_truth()) {
        session::ReportContext ctx;
        ctx.model_centre = bounding_box(model.points).center();
        ctx.registration_ms = report->registration_ms();
        const std::string text = dump_json(session::report_to_json(session::score_session(report->outcomes(), ctx)), 2);
        if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << text << "\n"; });
        if (report->has_truth()) std::cout << text << "\n";
    }
    return kOk;
}

}  // namespace

void register_replay(CLI::App& app) {
    auto args = std::make_shared<ReplayArgs>();
    auto* cmd = app.add_subcommand("replay", "Run the server's pipeline offline on a recording (serve --record or "
                                             "simulate -o) and report the poses");
    cmd->add_option("recording", args->recording, "the .ereg recording")->required()->check(CLI::ExistingFile);
    cmd->add_option("--model", args->model, "prepared model (PLY with normals) or a mesh, mm")->required()->check(CLI::ExistingFile);
    cmd->add_option("--json", args->json, "write the session report (docs/benchmarks.md keys)");
    cmd->add_option("--poses", args->poses, "write every processed frame's result as JSON lines (docs/cli.md)");
    cmd->add_option("--correction", args->correction, "region depth correction file")->check(CLI::ExistingFile);
    cmd->add_option("--roi", args->roi, "region X,Y,Z,RADIUS in the camera frame, mm (a served recording carries its own)")
        ->delimiter(',')->expected(4);
    cmd->add_option("--config", args->config, "JSON overriding pipeline settings (docs/cli.md)")->check(CLI::ExistingFile);
    cmd->add_flag("--realtime", args->realtime, "pace frames by their host timestamps instead of as fast as possible");
    cmd->add_flag("--all-frames", args->all_frames, "also process the frames the server dropped");
    cmd->add_option("--hl2ss-calibration", args->hl2ss_calibration,
                    "for an hl2ss recording (rm_depth_ahat.bin): the device's hl2ss calibration folder")
        ->check(CLI::ExistingDirectory);
    add_igtl_options(*cmd, args->igtl);
    add_view_options(*cmd, args->view);
    cmd->add_option("--port", args->port, "serve viewers (display apps, docs/protocol.md) on this TCP port; paces the "
                                          "replay in real time")->check(CLI::Range(0, 65535));
    cmd->add_option("--bind", args->bind, "with --port: address to listen on; beyond loopback a --token is required")
        ->capture_default_str();
    add_token_options(*cmd, args->token_args, "with --port or --ui-port: the shared secret viewers and the web view must send "
                                              "(required beyond loopback)");
    cmd->add_option("--wait-for-viewer", args->wait_for_viewer_s, "with --port: wait up to this long for a viewer before "
                                                                  "the first frame")->check(CLI::NonNegativeNumber);
    cmd->callback([args] { run_guarded("replay", [&] { return run_replay(*args); }); });
}

}  // namespace easyreg::cli
