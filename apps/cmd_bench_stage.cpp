// easyreg bench stage: the paper's stage experiment in simulation (docs/benchmarks.md,
// "Stage experiment"). A 3D-printed anatomy is moved between stage positions and held still at
// each while poses are recorded, through the session core (the code `serve` and `replay` run,
// the simulator as its frame source): the registration module registers afresh on every held
// frame (a "register now" COMMAND before each), the tracking module tracks through the whole
// motion. The depth correction is fitted once, from tool points traced at
// the start, as in the paper.
#include <spdlog/spdlog.h>

#include <map>
#include <mutex>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/bench/stage_errors.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/session/session_core.hpp"
#include "easyreg/sim/simulator_source.hpp"
#include "easyreg/sim/stage_plan.hpp"
#include "easyreg/tracking/pipeline.hpp"
#include "svg_plot.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct BenchStageArgs {
    std::string model, json, svg;
    std::vector<std::string> conditions;
    int poses = 50, x10_repetitions = 20, repetitions = 3, samples = 500;
    std::string sensor = "realistic";
};

/// The paper's figures for its registration module (Methods, "Comparison with industrial
/// solutions", and the conclusion): about 1.2 mm lateral, 1.7 mm depth, 1.8 deg about the
/// vertical; it reports the tracking module's only in its figure.
std::optional<double> paper_registration_figure(const std::string& condition) {
    if (condition == "x10" || condition == "x50") return 1.2;
    if (condition == "z50") return 1.7;
    if (condition == "rot15" || condition == "rot30") return 1.8;
    return std::nullopt;
}

struct ModuleResult {
    bench::StageErrorStats stats;
    std::size_t poses = 0, refused = 0;
};

struct ConditionResult {
    sim::StageCondition condition;
    int frames = 0, positions = 0;
    ModuleResult registration, tracking;
    double correction_reduction = 0.0;
    std::optional<std::string> correction_failed;
};

/// The world-frame pose of every TRACKING result, by frame index, and the correction's
/// reduction from the session's own STATUS.
struct PoseCollector : session::SessionSink {
    void on_frame(const session::SessionFrame& f) override {
        if (!f.result) return;
        std::lock_guard lock(mutex);
        auto& slot = poses[f.result->frame_sequence];
        if (f.result->pose_valid && f.result->T_world_model) slot = *f.result->T_world_model;
    }
    void on_status(const session::StatusEvent& s, std::uint64_t) override {
        std::lock_guard lock(mutex);
        if (const auto* c = std::get_if<session::CorrectionApplied>(&s)) correction_reduction = c->reduction;
        if (const auto* c = std::get_if<session::CorrectionFailed>(&s)) correction_failed = c->message;
    }
    std::mutex mutex;
    std::map<std::uint64_t, std::optional<Pose>> poses;  ///< frames processed; empty: not TRACKING
    double correction_reduction = 0.0;
    std::optional<std::string> correction_failed;  ///< the session's correction_failed STATUS
};

/// One module through the session core, as `serve` and `replay` run it: the simulator as the
/// frame source (the simulated user's region and tool points with the first frame), `plan`
/// saying which frames it plays and whether a "register now" COMMAND precedes each.
std::shared_ptr<PoseCollector> run_module(const sim::Simulator& simulator, const PointCloud& model,
                                          const std::shared_ptr<const CameraModel>& camera, sim::SimulatorSourcePlan plan) {
    // The phantom is 3D-printed: PLA reads more than 10 mm far (the seed paper), beyond the
    // default limit for a patient's skin, so the correction limit is raised as a user would.
    PipelineParams params;
    params.correction_limits.max_offset_mm = 20.0;
    TrackingPipeline pipeline(model, camera, params);
    session::SessionCore core(pipeline);
    auto collector = std::make_shared<PoseCollector>();
    const std::size_t frames = plan.frames.empty() ? static_cast<std::size_t>(simulator.scenario().frames) : plan.frames.size();
    core.add_sink(collector, {"stage", frames + 1});  // keeps every frame: the source is not live
    sim::SimulatorSource source(simulator, model, camera, {}, std::move(plan));
    core.run(source);
    return collector;
}

/// The held frames' poses by position, and the count of held frames without one.
ModuleResult held_poses(const PoseCollector& c, const sim::StagePlan& plan, std::vector<std::vector<Pose>>& by_position) {
    ModuleResult m;
    by_position.assign(plan.holds.size(), {});
    for (std::size_t k = 0; k < plan.holds.size(); ++k)
        for (int f = plan.holds[k].first_frame; f < plan.holds[k].first_frame + plan.holds[k].frames; ++f) {
            ++m.poses;
            const auto it = c.poses.find(static_cast<std::uint64_t>(f));
            if (it != c.poses.end() && it->second) by_position[k].push_back(*it->second);
            else ++m.refused;
        }
    return m;
}

ConditionResult run_condition(const TriangleMesh& mesh, const PointCloud& model, const std::shared_ptr<const CameraModel>& camera,
                              const sim::StageCondition& c, const BenchStageArgs& a) {
    sim::StageTiming timing;
    timing.poses_per_position = a.poses;
    sim::StagePlan plan = sim::make_stage_plan(mesh, c, timing);
    plan.scenario.sensor = sim::sensor_preset(a.sensor);
    const sim::Simulator simulator(mesh, *camera, plan.scenario);
    ConditionResult out;
    out.condition = c;
    out.frames = plan.scenario.frames;
    out.positions = static_cast<int>(plan.holds.size());
    // Tracking: every frame, through the motion. Registration: only the held frames, each
    // registered afresh.
    std::cerr << c.name << ": tracking module\r" << std::flush;
    const auto tracked = run_module(simulator, model, camera, {});
    sim::SimulatorSourcePlan held{{}, true};
    for (const auto& h : plan.holds)
        for (int f = h.first_frame; f < h.first_frame + h.frames; ++f) held.frames.push_back(f);
    std::cerr << c.name << ": registration module\r" << std::flush;
    const auto registered = run_module(simulator, model, camera, std::move(held));
    std::cerr << std::string(40, ' ') << "\r";
    out.correction_reduction = tracked->correction_reduction;
    out.correction_failed = tracked->correction_failed;

    std::vector<Vec3> offsets;
    std::vector<double> rotations;
    for (const auto& h : plan.holds) {
        offsets.push_back(h.offset_mm);
        rotations.push_back(h.rotation_deg);
    }
    const Vec3 centre = bounding_box(model.points).center();
    std::vector<std::vector<Pose>> poses;
    out.registration = held_poses(*registered, plan, poses);
    out.registration.stats = bench::stage_relative_errors(poses, offsets, rotations, c.rotation, centre, a.samples, 1);
    out.tracking = held_poses(*tracked, plan, poses);
    out.tracking.stats = bench::stage_relative_errors(poses, offsets, rotations, c.rotation, centre, a.samples, 2);
    return out;
}

nlohmann::json stats_json(const ModuleResult& m) {
    auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
    return {{"samples", m.stats.samples},
            {"median", opt(m.stats.median)},
            {"q25", opt(m.stats.q25)},
            {"q75", opt(m.stats.q75)},
            {"vector_median", opt(m.stats.vector_median)},
            {"vector_q25", opt(m.stats.vector_q25)},
            {"vector_q75", opt(m.stats.vector_q75)},
            {"held_frames", m.poses},
            {"refused_frames", m.refused},
            {"positions_without_pose", m.stats.positions_without_pose}};
}

std::string cell(const ModuleResult& m) {
    if (!m.stats.median) return "no pose";
    std::ostringstream s;
    s << std::fixed << std::setprecision(2) << *m.stats.median << " (" << *m.stats.q25 << "-" << *m.stats.q75 << ")";
    return s.str();
}

std::string stage_svg(const std::vector<ConditionResult>& results) {
    // The paper's figure (a): median relative error per condition, the registration module and
    // the tracking module, with the IQR as a band; translations and rotations in two panels.
    PlotSpec spec{"Stage experiment (simulation): relative error, median and IQR", "condition", "relative error", false, 2};
    PlotPanel trans{"translations (mm): x10, x50, z50", {}}, rot{"rotations about the vertical (deg)", {}};
    for (const char* module : {"registration", "tracking"}) {
        PlotSeries med{std::string(module) + " median", {}, {}, false}, lo{std::string(module) + " q25", {}, {}, true},
            hi{std::string(module) + " q75", {}, {}, true};
        PlotSeries rmed = med, rlo = lo, rhi = hi;
        double xt = 0;
        for (const auto& r : results) {
            const ModuleResult& m = std::string(module) == "registration" ? r.registration : r.tracking;
            if (!m.stats.median) continue;
            const double x = r.condition.rotation ? r.condition.amount : ++xt;
            PlotSeries* line[3] = {&med, &lo, &hi};
            if (r.condition.rotation) line[0] = &rmed, line[1] = &rlo, line[2] = &rhi;
            const double y[3] = {*m.stats.median, *m.stats.q25, *m.stats.q75};
            for (int i = 0; i < 3; ++i) line[i]->x.push_back(x), line[i]->y.push_back(y[i]);
        }
        for (auto* s : {&med, &lo, &hi}) trans.series.push_back(*s);
        for (auto* s : {&rmed, &rlo, &rhi}) rot.series.push_back(*s);
    }
    return render_svg(spec, {trans, rot});
}

int run_bench_stage(const BenchStageArgs& a) {
    const TriangleMesh mesh = load_anatomy_mesh(a.model);
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const std::shared_ptr<const CameraModel> camera = load_camera_or_default("");
    std::vector<sim::StageCondition> conditions;
    for (const auto& c : sim::stage_conditions(a.x10_repetitions, a.repetitions))
        if (a.conditions.empty() || std::find(a.conditions.begin(), a.conditions.end(), c.name) != a.conditions.end())
            conditions.push_back(c);
    spdlog::set_level(spdlog::level::warn);
    std::vector<ConditionResult> results;
    std::cout << std::left << std::setw(8) << "cond." << std::setw(7) << "unit" << std::setw(24) << "registration med (IQR)"
              << std::setw(24) << "tracking med (IQR)" << std::setw(8) << "paper" << "refused reg/trk\n";
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& c : conditions) {
        results.push_back(run_condition(mesh, model, camera, c, a));
        const auto& r = results.back();
        const auto paper = paper_registration_figure(c.name);
        std::ostringstream p;
        if (paper) p << *paper;
        std::cout << std::left << std::setw(8) << c.name << std::setw(7) << (c.rotation ? "deg" : "mm") << std::setw(24)
                  << cell(r.registration) << std::setw(24) << cell(r.tracking) << std::setw(8) << (paper ? p.str() : "-")
                  << r.registration.refused << "/" << r.registration.poses << ", " << r.tracking.refused << "/"
                  << r.tracking.poses << "\n"
                  << std::flush;
        // Said where the table is read: an uncorrected run still fills every cell (it once
        // went unnoticed for days, the correction_reduction key 0 in the JSON).
        if (r.correction_failed)
            std::cout << "  " << c.name << " ran WITHOUT the depth correction: " << *r.correction_failed << "\n";
        rows.push_back({{"condition", c.name},
                        {"unit", c.rotation ? "deg" : "mm"},
                        {"amount", c.amount},
                        {"in_paper", c.in_paper},
                        {"positions", r.positions},
                        {"frames", r.frames},
                        {"correction_reduction", r.correction_reduction},
                        {"correction_failed", r.correction_failed ? nlohmann::json(*r.correction_failed) : nlohmann::json(nullptr)},
                        {"paper_registration_median", paper ? nlohmann::json(*paper) : nlohmann::json(nullptr)},
                        {"registration", stats_json(r.registration)},
                        {"tracking", stats_json(r.tracking)}});
    }
    std::cout << "relative error = |measured - known motion| between poses of adjacent positions (" << a.samples
              << " pairs per condition), median (q25-q75); paper: its registration module's figure\n";
    if (!a.json.empty()) {
        const nlohmann::json out = {{"model", std::filesystem::path(a.model).filename().string()},
                                    {"poses_per_position", a.poses},
                                    {"samples", a.samples},
                                    {"conditions", rows}};
        write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    }
    if (!a.svg.empty()) write_file_atomically(a.svg, [&](std::ostream& os) { os << stage_svg(results); });
    return kOk;
}

}  // namespace

void register_bench_stage(CLI::App& bench) {
    auto args = std::make_shared<BenchStageArgs>();
    args->model = (bundled_data_dir() / "spine_lumbar_L1-L5_vhm.ply").string();
    auto* cmd = bench.add_subcommand("stage", "The paper's stage experiment in simulation: a 3D-printed anatomy moved "
                                              "10/50 mm and rotated 15-180 deg, relative error of the registration "
                                              "and tracking modules (docs/benchmarks.md)");
    cmd->add_option("--model", args->model, "anatomy mesh in mm (printed in PLA)")->capture_default_str()->check(CLI::ExistingFile);
    std::vector<std::string> names;
    for (const auto& c : sim::stage_conditions()) names.push_back(c.name);
    cmd->add_option("--conditions", args->conditions, "only these conditions")->check(CLI::IsMember(names));
    add_sensor_option(cmd, &args->sensor);
    cmd->add_option("--poses", args->poses, "poses recorded at each position")->capture_default_str()->check(CLI::Range(2, 1000));
    cmd->add_option("--x10-repetitions", args->x10_repetitions, "back-and-forth moves of the 10 mm condition")
        ->capture_default_str()->check(CLI::Range(1, 100));
    cmd->add_option("--repetitions", args->repetitions, "back-and-forth moves of the other conditions")
        ->capture_default_str()->check(CLI::Range(1, 100));
    cmd->add_option("--samples", args->samples, "pose pairs drawn per condition")->capture_default_str()->check(CLI::Range(1, 100000));
    cmd->add_option("--json", args->json, "write the results (keys: docs/benchmarks.md)");
    cmd->add_option("--svg", args->svg, "write the figure");
    cmd->callback([args] { run_guarded("bench stage", [&] { return run_bench_stage(*args); }); });
}

}  // namespace easyreg::cli
