// easyreg bench global: global registration on simulated AHAT scenes of every mesh in a folder,
// from random orientations, with the uniform-sampling ablation in the same run.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/bench/baselines.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/global_registration.hpp"
#include "easyreg/bench/registration_trial.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct BenchGlobalArgs {
    std::string meshes;
    std::string camera;
    std::string json;
    int trials = 10;
    std::uint64_t seed = 1;
    std::string sensor = "realistic";
    bool ablation = true;
    bool baselines = false;
};

constexpr double kMaxBackfaceFraction = 0.1;

struct TrialRecord {
    bool valid = false, right = false;
    double rot_deg = 0, trans_mm = 0;
    StageTimings t;
    /// A second find agreed (GlobalResult::confirmed): what the served session requires.
    bool confirmed = false;
};


/// `confirmation`: the records come from our registration, which confirms (baselines do not).
nlohmann::json summarize(const std::vector<TrialRecord>& rs, bool confirmation = true) {
    std::vector<double> rot, trans;
    int ok = 0, wrong_valid = 0, flagged = 0, confirmed_right = 0, wrong_confirmed = 0;
    nlohmann::json wrong_errors = nlohmann::json::array();  // a flip, or a biased pose just past the bound?
    for (const auto& r : rs) {
        confirmed_right += r.valid && r.confirmed && r.right;
        wrong_confirmed += r.valid && r.confirmed && !r.right;
        if (r.valid && r.right) {
            ++ok;
            rot.push_back(r.rot_deg);
            trans.push_back(r.trans_mm);
        } else if (r.valid) {
            ++wrong_valid;
            wrong_errors.push_back({{"rotation_deg", r.rot_deg}, {"translation_mm", r.trans_mm}});
        } else {
            ++flagged;
        }
    }
    auto stage = [&](double StageTimings::*field) {
        std::vector<double> v;
        for (const auto& r : rs) v.push_back(r.t.*field);
        return nlohmann::json{{"median_ms", quantile(v, 0.5)}, {"p95_ms", quantile(v, 0.95)}};
    };
    std::vector<double> total;
    for (const auto& r : rs) total.push_back(r.t.total_ms);
    const double n = static_cast<double>(std::max<std::size_t>(rs.size(), 1));
    nlohmann::json out = {{"trials", rs.size()},
            {"success_rate", ok / n},
            {"wrong_but_valid", wrong_valid},
            {"wrong_but_valid_errors", wrong_errors},
            {"flagged_failures", flagged},
            {"median_rotation_error_deg", quantile(rot, 0.5)},
            {"p95_rotation_error_deg", quantile(rot, 0.95)},
            {"median_translation_error_mm", quantile(trans, 0.5)},
            {"p95_translation_error_mm", quantile(trans, 0.95)},
            {"median_time_ms", quantile(total, 0.5)},
            {"p95_time_ms", quantile(total, 0.95)},
            {"stages",
             {{"filter", stage(&StageTimings::filter_ms)},
              {"normals", stage(&StageTimings::normals_ms)},
              {"descriptors", stage(&StageTimings::descriptors_ms)},
              {"matching", stage(&StageTimings::matching_ms)},
              {"clique", stage(&StageTimings::clique_ms)},
              {"rotation", stage(&StageTimings::rotation_ms)},
              {"translation", stage(&StageTimings::translation_ms)},
              {"refinement", stage(&StageTimings::refinement_ms)},
              {"validation", stage(&StageTimings::validation_ms)},
              {"symmetry", stage(&StageTimings::symmetry_ms)},
              {"total", stage(&StageTimings::total_ms)}}}};
    if (confirmation) {
        out["confirmed_rate"] = confirmed_right / n;
        out["wrong_but_confirmed"] = wrong_confirmed;
    }
    return out;
}

// Orientation sets: "table" = any yaw, tilt up to 30 deg; "so3" = uniform over rotations.
Vec3 random_rotation_deg(const std::string& set, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Eigen::Matrix3d R;
    if (set == "so3") {
        // Uniform unit quaternion (Shoemake), from our own generator so runs are reproducible.
        const double u1 = u(rng), u2 = 2 * M_PI * u(rng), u3 = 2 * M_PI * u(rng);
        const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(u3), std::sqrt(1 - u1) * std::sin(u2),
                                   std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3));
        R = q.normalized().toRotationMatrix();
    } else {
        const double yaw = (2 * u(rng) - 1) * M_PI, tilt = u(rng) * M_PI / 6, axis = 2 * M_PI * u(rng);
        R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
            Eigen::AngleAxisd(tilt, Vec3(std::cos(axis), std::sin(axis), 0)).toRotationMatrix();
    }
    const Eigen::AngleAxisd aa(R);
    return aa.axis() * aa.angle() * 180.0 / M_PI;
}

int run_bench_global(const BenchGlobalArgs& a) {
    const auto camera = load_camera_or_default(a.camera);
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(a.meshes)) {
        const std::string ext = lower_extension(e.path());
        if (ext == ".ply" || ext == ".stl" || ext == ".obj") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw InputError(a.meshes + ": no .ply/.stl/.obj meshes in this folder");

    nlohmann::json out = {{"config", {{"trials_per_set", a.trials}, {"seed", a.seed},
                                      {"sets", {"table", "so3"}}, {"distance_mm", {300, 700}},
                                      {"max_backface_fraction", kMaxBackfaceFraction}}}};
    std::vector<TrialRecord> all, ablation_all;
    std::map<std::string, std::vector<TrialRecord>> baseline_all;
    const std::vector<std::string> baseline_names = a.baselines ? bench::available_baselines() : std::vector<std::string>{};
    std::map<std::string, std::vector<TrialRecord>> by_set;
    std::map<std::string, int> excluded;
    for (const auto& file : files) {
        TriangleMesh mesh;
        try {
            mesh = load_anatomy_mesh(file);
        } catch (const InputError& e) {
            std::cerr << "skipping " << file.filename().string() << ": " << e.what() << "\n";
            out["skipped"][file.filename().string()] = e.what();
            continue;
        }
        const PointCloud model = prepare_model_from_mesh(mesh).cloud;
        const GlobalRegistration reg(model);
        GlobalRegistrationParams uniform_params;
        uniform_params.scene_features.sampling = KeypointSampling::uniform;
        std::unique_ptr<GlobalRegistration> uniform;
        if (a.ablation) uniform = std::make_unique<GlobalRegistration>(model, uniform_params);
        std::vector<TrialRecord> mesh_records, mesh_ablation;
        int mesh_excluded = 0, redraws = 0;
        std::map<std::string, std::vector<TrialRecord>> mesh_baselines;
        for (const std::string set : {"table", "so3"}) {
            std::mt19937_64 rng(a.seed * 7919 + std::hash<std::string>{}(file.filename().string() + set));
            std::uniform_real_distribution<double> dist(300, 700), elev(45, 75), az(-120, -60);
            for (int k = 0; k < a.trials; ++k) {
                bench::TrialSpec spec;
                spec.rotation_deg = random_rotation_deg(set, rng);
                spec.distance_mm = dist(rng);
                spec.elevation_deg = elev(rng);
                spec.azimuth_deg = az(rng);
                spec.seed = a.seed * 1000 + static_cast<std::uint64_t>(k);
                spec.sensor = sim::sensor_preset(a.sensor);
                const bench::Trial trial = bench::make_trial(mesh, *camera, spec);
                // An open mesh (a face crop) lying face down shows the hollow back of its
                // surface, which no patient shows a camera: such a view is not a trial.
                if (trial.backface_fraction > kMaxBackfaceFraction) {
                    ++excluded[set];
                    ++mesh_excluded;
                    --k;
                    if (++redraws > 20 * a.trials) throw InputError(file.string() + ": almost every view sees the back of an open surface");
                    continue;
                }
                auto run = [&](const GlobalRegistration& g) {
                    const GlobalResult r = g.register_scene(trial.scene_camera);
                    const auto e = pose_error(r.T_camera_model, trial.T_camera_model_truth, trial.model_centre);
                    return TrialRecord{r.valid, e.rotation_deg < 5.0 && e.translation_mm < 5.0, e.rotation_deg,
                                       e.translation_mm, r.timings, r.confirmed};
                };
                const TrialRecord rec = run(reg);
                mesh_records.push_back(rec);
                by_set[set].push_back(rec);
                if (uniform) mesh_ablation.push_back(run(*uniform));
                if (!baseline_names.empty()) {
                    StageTimings ft;
                    const FeatureCloud scene_features = reg.describe_scene(trial.scene_camera, &ft);
                    const double feature_ms = ft.filter_ms + ft.normals_ms + ft.descriptors_ms;
                    for (const auto& name : baseline_names) {
                        const auto b = bench::run_baseline(name, reg.model_features(), scene_features,
                                                           1.5 * reg.params().scene_features.voxel_mm);
                        const auto e = pose_error(b.T_camera_model, trial.T_camera_model_truth, trial.model_centre);
                        TrialRecord br{b.returned, e.rotation_deg < 5.0 && e.translation_mm < 5.0, e.rotation_deg,
                                       e.translation_mm, {}};
                        br.t.descriptors_ms = feature_ms;
                        br.t.total_ms = feature_ms + b.solve_ms;
                        mesh_baselines[name].push_back(br);
                        baseline_all[name].push_back(br);
                    }
                }
                std::cerr << "\r" << file.filename().string() << " " << set << " " << (k + 1) << "/" << a.trials
                          << std::flush;
            }
        }
        std::cerr << "\n";
        auto& m = out["meshes"][file.filename().string()];
        m = summarize(mesh_records);
        m["excluded_back_views"] = mesh_excluded;
        for (const auto& [name, recs] : mesh_baselines) m["baselines"][name] = summarize(recs, false);
        if (uniform) m["uniform_sampling"] = summarize(mesh_ablation);
        all.insert(all.end(), mesh_records.begin(), mesh_records.end());
        ablation_all.insert(ablation_all.end(), mesh_ablation.begin(), mesh_ablation.end());
        std::cout << file.filename().string() << ": success " << m["success_rate"].get<double>() * 100
                  << " %, wrong-but-valid " << m["wrong_but_valid"] << ", confirmed and right "
                  << m["confirmed_rate"].get<double>() * 100 << " %, wrong-but-confirmed " << m["wrong_but_confirmed"]
                  << ", median " << m["median_time_ms"].get<double>() << " ms"
                  << (uniform ? ", uniform sampling success " +
                                    std::to_string(m["uniform_sampling"]["success_rate"].get<double>() * 100) + " %"
                              : std::string())
                  << "\n";
    }
    out["overall"] = summarize(all);
    for (const auto& [set, recs] : by_set) {
        out["sets"][set] = summarize(recs);
        out["sets"][set]["excluded_back_views"] = excluded[set];
    }
    if (a.ablation) out["ablation"]["uniform_sampling"] = summarize(ablation_all);
    for (const auto& [name, recs] : baseline_all) {
        out["baselines"][name] = summarize(recs, false);
        std::cout << "baseline " << name << ": success " << out["baselines"][name]["success_rate"].get<double>() * 100
                  << " %, wrong-but-returned " << out["baselines"][name]["wrong_but_valid"] << ", median "
                  << out["baselines"][name]["median_time_ms"].get<double>() << " ms (same features)\n";
    }
    std::cout << "overall: success " << out["overall"]["success_rate"].get<double>() * 100 << " % (table "
              << out["sets"]["table"]["success_rate"].get<double>() * 100 << " %, SO(3) "
              << out["sets"]["so3"]["success_rate"].get<double>() * 100 << " %), wrong-but-valid "
              << out["overall"]["wrong_but_valid"] << ", confirmed and right "
              << out["overall"]["confirmed_rate"].get<double>() * 100 << " %, wrong-but-confirmed "
              << out["overall"]["wrong_but_confirmed"] << ", median " << out["overall"]["median_time_ms"].get<double>()
              << " ms, p95 " << out["overall"]["p95_time_ms"].get<double>() << " ms\n";
    if (!a.json.empty())
        write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    return kOk;
}

}  // namespace

void register_bench_global(CLI::App& bench) {
    auto args = std::make_shared<BenchGlobalArgs>();
    args->meshes = bundled_data_dir().string();
    auto* cmd = bench.add_subcommand("global", "Global registration on simulated AHAT scenes of every mesh "
                                               "in a folder, random orientations (table set and all of SO(3))");
    cmd->add_option("--meshes", args->meshes, "folder of anatomy meshes in mm (every .ply/.stl/.obj)")
        ->capture_default_str()->check(CLI::ExistingDirectory);
    cmd->add_option("--trials", args->trials, "trials per mesh and orientation set")->capture_default_str()
        ->check(CLI::Range(1, 100000));
    cmd->add_option("--json", args->json, "write the results as JSON (keys: docs/benchmarks.md)");
    cmd->add_option("--camera", args->camera, "camera model; default: the bundled AHAT table")->check(CLI::ExistingFile);
    add_sensor_option(cmd, &args->sensor);
    cmd->add_option("--seed", args->seed, "seed for orientations, distances and sensor noise")->capture_default_str();
    cmd->add_flag("!--no-ablation", args->ablation, "skip the uniform-sampling ablation");
    cmd->add_flag("--baselines", args->baselines, "also run PCL's SampleConsensusPrerejective and (if built "
                                                   "with Open3D) Open3D's RANSAC and FGR on the same features");
    cmd->callback([args] { run_guarded("bench global", [&] { return run_bench_global(*args); }); });
}

void register_bench(CLI::App& app) {
    auto* bench = app.add_subcommand("bench", "Benchmarks (docs/benchmarks.md)");
    bench->require_subcommand(1);
    register_bench_global(*bench);
    register_bench_solver(*bench);
    register_bench_icp(*bench);
    register_bench_tracking(*bench);
    register_bench_session(*bench);
    register_bench_stage(*bench);
}

}  // namespace easyreg::cli
