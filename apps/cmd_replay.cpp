// easyreg replay REC.ereg --model MODEL: the server's pipeline offline on a recording, the same
// code path as `serve`; a recording made by `serve --record` replays to the served poses.
#include <spdlog/spdlog.h>

#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_common.hpp"
#include "easyreg/depth_correction_io.hpp"
#include "easyreg/file_util.hpp"
#include "easyreg/net/session_processor.hpp"
#include "easyreg/net/session_report.hpp"
#include "pipeline_config.hpp"

namespace easyreg::cli {
namespace {

struct ReplayArgs {
    std::string recording, model, json, poses, correction, config;
    std::vector<double> roi;
    bool realtime = false, all_frames = false;
};

nlohmann::json pose_line(const FrameResult& r) {
    nlohmann::json T = nlohmann::json::array();
    for (int i = 0; i < 12; ++i) T.push_back(r.T_camera_model.matrix()(i / 4, i % 4));
    return {{"sequence", r.frame_sequence}, {"state", state_name(r.state)}, {"reason", reason_name(r.reason)},
            {"pose_valid", r.pose_valid}, {"T_camera_model", T}, {"rmse_mm", r.rmse_mm},
            {"inlier_fraction", r.inlier_fraction}, {"processing_ms", r.processing_ms}};
}

int run_replay(const ReplayArgs& a) {
    SessionConfig config;
    if (!a.config.empty()) apply_config_file(a.config, config);
    RecordingReader reader(a.recording);
    const PointCloud model = load_model_cloud(a.model);
    std::shared_ptr<const CameraModel> camera(&reader.camera(), [](const CameraModel*) {});
    TrackingPipeline pipeline(model, camera, config.pipeline);
    if (!a.correction.empty()) pipeline.set_correction(load_depth_correction(a.correction));
    if (!a.roi.empty()) {
        if (a.roi.size() != 4 || a.roi[3] <= 0) throw UsageError("--roi takes X,Y,Z,RADIUS (camera frame, mm)");
        pipeline.set_region(SphereRegion{Vec3(a.roi[0], a.roi[1], a.roi[2]), a.roi[3]}, RegionFrame::camera);
    }
    net::SessionProcessor processor(pipeline);
    const auto events = net::read_events(a.recording);
    std::size_t next_event = 0;
    std::ofstream poses;
    if (!a.poses.empty()) {
        poses.open(a.poses, std::ios::trunc);
        if (!poses) throw OutputError(a.poses + ": cannot write");
    }
    std::vector<net::FrameOutcome> outcomes;
    bool have_truth = false;
    std::uint64_t index = 0, skipped = 0;
    std::optional<std::int64_t> first_ticks;
    const auto t0 = std::chrono::steady_clock::now();
    while (auto rec = reader.next()) {
        for (; next_event < events.size() && events[next_event].before_frame <= index; ++next_event)
            processor.apply(events[next_event].event);
        ++index;
        if (rec->server_dropped && !a.all_frames) {
            ++skipped;
            continue;
        }
        if (!first_ticks) first_ticks = rec->frame.host_ticks;
        const double t_s = (rec->frame.host_ticks - *first_ticks) * 1e-7;
        if (a.realtime) std::this_thread::sleep_until(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                               std::chrono::duration<double>(t_s)));
        const FrameResult r = processor.process(rec->frame);
        for (const auto& s : processor.take_status()) spdlog::info("status: {}", s);
        if (poses.is_open()) poses << pose_line(r).dump() << "\n";
        net::FrameOutcome o;
        o.sequence = r.frame_sequence;
        o.t_s = t_s;
        o.T_camera_model_truth = rec->T_camera_model_truth;
        have_truth = have_truth || rec->T_camera_model_truth.has_value();
        o.answered = true;
        o.state = r.state;
        o.reason = r.reason;
        o.registered = r.registered;
        o.pose_valid = r.pose_valid;
        o.T_camera_model = r.T_camera_model;
        o.server_latency_ms = r.processing_ms;
        o.answered_s = t_s + r.processing_ms * 1e-3;
        outcomes.push_back(o);
    }
    if (reader.damage().any()) spdlog::warn("{}: {}", a.recording, reader.damage().describe());
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& c = pipeline.counters();
    std::cout << "replayed " << outcomes.size() << " frames in " << wall_s << " s (" << skipped
              << " the server had dropped, skipped): tracked " << c.tracked << ", registrations " << c.registrations
              << " (" << c.registrations_failed << " failed), recoveries " << c.recoveries << "\n";
    if (!a.json.empty() || have_truth) {
        net::ReportContext ctx;
        ctx.model_centre = bounding_box(model.points).center();
        const std::string report = net::session_report_json(outcomes, ctx);
        if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << report << "\n"; });
        if (have_truth) std::cout << report << "\n";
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
    cmd->add_option("--poses", args->poses, "write every frame's result as JSON lines");
    cmd->add_option("--correction", args->correction, "region depth correction file")->check(CLI::ExistingFile);
    cmd->add_option("--roi", args->roi, "region X,Y,Z,RADIUS in the camera frame, mm (a served recording carries its own)")
        ->delimiter(',')->expected(4);
    cmd->add_option("--config", args->config, "JSON overriding pipeline settings (docs/cli.md)")->check(CLI::ExistingFile);
    cmd->add_flag("--realtime", args->realtime, "pace frames by their host timestamps instead of as fast as possible");
    cmd->add_flag("--all-frames", args->all_frames, "also process the frames the server dropped");
    cmd->callback([args] { run_guarded("replay", [&] { return run_replay(*args); }); });
}

}  // namespace easyreg::cli
