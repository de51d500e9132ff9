// easyreg bench tracking: a simulated 45 Hz session with the anatomy moving; every frame is
// tracked by each method from its own previous pose, as the server's tracker will.
#include <chrono>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_box_crop.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/icp.hpp"
#include "easyreg/bench/registration_trial.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/sim/simulator.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct BenchTrackingArgs {
    std::string model, camera, json;
    double seconds = 10.0;
    double speed_mm_s = 100.0, angular_deg_s = 30.0;
    int pixel_stride = 2;
    double box_margin_mm = 5.0;
    std::uint64_t seed = 1;
    std::string sensor = "realistic";
    double grid_cell_factor = 1.0;
    std::vector<std::string> methods{"fast_icp", "fast_point_to_plane", "robust_point_to_plane"};
};

/// The anatomy sways on the table: a 0.25 Hz figure whose peak speed is `speed` mm/s and whose
/// rotation rates peak near `angular` deg/s (three incommensurate axes); the head sways too.
sim::Scenario moving_scenario(const TriangleMesh& mesh, const BenchTrackingArgs& a) {
    sim::Scenario sc = sim::make_scenario(mesh);
    sc.frames = static_cast<int>(a.seconds * sc.fps);
    sc.seed = a.seed;
    sc.sensor = sim::sensor_preset(a.sensor);
    auto& m = sc.anatomy_motion;
    m.sway_hz = 0.25;
    const double w = 2.0 * M_PI * m.sway_hz;
    m.sway_amplitude_mm = Vec3(0.85, 0.45, 0.15).normalized() * (a.speed_mm_s / w);
    m.rotation_jitter_deg = Vec3(0.7, 0.55 / 1.37, 0.3 / 0.71) * (a.angular_deg_s / w);
    return sc;
}

IcpMethod method_by_name(const std::string& name) {
    if (const auto m = icp_method_named(name)) return *m;
    throw UsageError("unknown method '" + name + "'");
}

struct Track {
    IcpMethod method;
    Pose T_camera_model;
    std::vector<double> time_ms, trans_mm, rot_deg, points, iterations;
};

nlohmann::json summary(const Track& t) {
    int over = 0;
    for (double e : t.trans_mm) over += e > 5.0;
    return {{"median_time_ms", median(t.time_ms)}, {"p95_time_ms", quantile(t.time_ms, 0.95)},
            {"p99_time_ms", quantile(t.time_ms, 0.99)},
            {"median_translation_error_mm", median(t.trans_mm)}, {"p95_translation_error_mm", quantile(t.trans_mm, 0.95)},
            {"median_rotation_error_deg", median(t.rot_deg)}, {"p95_rotation_error_deg", quantile(t.rot_deg, 0.95)},
            {"frames_over_5mm", over}, {"median_scene_points", median(t.points)},
            {"median_iterations", median(t.iterations)}};
}

int run_bench_tracking(const BenchTrackingArgs& a) {
    const auto camera = load_camera_or_default(a.camera);
    const TriangleMesh mesh = load_anatomy_mesh(a.model);
    IcpTarget model(prepare_model_from_mesh(mesh).cloud);  // built once, as the server does
    const auto tg = Clock::now();
    if (a.grid_cell_factor > 0) model.build_surface_grid(10.0, a.grid_cell_factor);
    const double grid_ms = std::chrono::duration<double, std::milli>(Clock::now() - tg).count();
    const Aabb box = bounding_box(model.cloud().points);
    const sim::Scenario sc = moving_scenario(mesh, a);
    const sim::Simulator simulator(mesh, *camera, sc);
    const double bias = sim::material_by_name(sc.anatomy_material).depth_bias_mm;

    std::vector<Track> tracks;
    for (const auto& n : a.methods) tracks.push_back({method_by_name(n), Pose::Identity(), {}, {}, {}, {}, {}});
    // Render and convert every frame first, so the simulator's threads never compete with the
    // timed tracking updates.
    std::vector<double> cloud_ms;
    std::vector<PointCloud> clouds;
    std::vector<Pose> truth;
    double peak_speed = 0, peak_rate = 0;
    for (int f = 0; f < sc.frames; ++f) {
        const sim::SimulatedFrame sf = simulator.render(f);
        if (f > 0) {
            const Pose& prev = truth.back();
            peak_speed = std::max(peak_speed, (sf.T_camera_model * box.center() - prev * box.center()).norm() * sc.fps);
            peak_rate = std::max(peak_rate, rotation_angle_deg(sf.T_camera_model.linear() * prev.linear().transpose()) * sc.fps);
        }
        truth.push_back(sf.T_camera_model);
        const auto t0 = Clock::now();
        FrameCloudParams fp;
        fp.pixel_stride = a.pixel_stride;
        fp.compute_normals = true;
        FrameCloud fc = frame_to_cloud(sf.frame, *camera, fp);
        cloud_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        // Idealised region depth correction (the simulator's known skin bias), as bench global.
        for (auto& p : fc.cloud.points) p -= bias * p.normalized();
        clouds.push_back(std::move(fc.cloud));
        std::cerr << "\rrendering " << f + 1 << "/" << sc.frames << std::flush;
    }
    std::cerr << "\n";
    for (auto& t : tracks) {
        t.T_camera_model = truth.front();  // as handed over by registration
        for (std::size_t f = 0; f < clouds.size(); ++f) {
            const auto t1 = Clock::now();
            // The paper's rule: start from the last tracked pose. (Moving it on by the last
            // frame's motion was tried: an error left in a weakly constrained direction is then
            // doubled into the next start, and point-to-plane tracks ran away.)
            const Pose start = t.T_camera_model;
            const PointCloud scene = crop_to_model_box(clouds[f], box, start, a.box_margin_mm);
            const RefineResult r = refine(model, scene, start, tracking_params(t.method));
            t.time_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
            t.T_camera_model = r.T_camera_model;
            const auto e = pose_error(r.T_camera_model, truth[f], box.center());
            t.trans_mm.push_back(e.translation_mm);
            t.rot_deg.push_back(e.rotation_deg);
            t.points.push_back(static_cast<double>(scene.size()));
            t.iterations.push_back(r.iterations);
        }
    }
    nlohmann::json out = {{"config", {{"model", std::filesystem::path(a.model).filename().string()},
                                      {"frames", sc.frames}, {"fps", sc.fps}, {"pixel_stride", a.pixel_stride},
                                      {"box_margin_mm", a.box_margin_mm}, {"seed", a.seed}}},
                          {"motion", {{"peak_speed_mm_s", peak_speed}, {"peak_rotation_rate_deg_s", peak_rate}}},
                          {"frame_to_cloud_median_ms", median(cloud_ms)},
                          {"model", {{"points", model.cloud().size()}, {"spacing_mm", model.spacing_mm()},
                                     {"surface_grid_build_ms", grid_ms}}}};
    std::cout << "motion: peak " << std::fixed << std::setprecision(1) << peak_speed << " mm/s, " << peak_rate
              << " deg/s; frame to cloud (normals) median " << std::setprecision(2) << median(cloud_ms) << " ms\n";
    std::cout << std::left << std::setw(24) << "method" << std::right << std::setw(10) << "ms med" << std::setw(9)
              << "ms p95" << std::setw(10) << "mm med" << std::setw(9) << "mm p95" << std::setw(10) << "deg med"
              << std::setw(9) << "deg p95" << std::setw(8) << ">5mm" << std::setw(8) << "points\n";
    for (const auto& t : tracks) {
        const auto s = summary(t);
        out["methods"][method_name(t.method)] = s;
        std::cout << std::left << std::setw(24) << method_name(t.method) << std::right << std::setprecision(2)
                  << std::setw(10) << s["median_time_ms"].get<double>() << std::setw(9) << s["p95_time_ms"].get<double>()
                  << std::setprecision(3) << std::setw(10) << s["median_translation_error_mm"].get<double>()
                  << std::setw(9) << s["p95_translation_error_mm"].get<double>() << std::setw(10)
                  << s["median_rotation_error_deg"].get<double>() << std::setw(9)
                  << s["p95_rotation_error_deg"].get<double>() << std::setw(8) << s["frames_over_5mm"].get<int>()
                  << std::setprecision(0) << std::setw(8) << s["median_scene_points"].get<double>() << "\n";
    }
    if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    return kOk;
}

}  // namespace

void register_bench_tracking(CLI::App& bench) {
    auto args = std::make_shared<BenchTrackingArgs>();
    args->model = (bundled_data_dir() / "spine_lumbar_L1-L5_vhm.ply").string();
    auto* cmd = bench.add_subcommand("tracking", "Frame-to-frame tracking on a simulated 45 Hz session with the "
                                                 "anatomy moving: per-frame time and error per method");
    cmd->add_option("--model", args->model, "anatomy mesh in mm")->capture_default_str()->check(CLI::ExistingFile);
    cmd->add_option("--camera", args->camera, "camera model; default: the bundled AHAT table")->check(CLI::ExistingFile);
    cmd->add_option("--seconds", args->seconds, "session length")->capture_default_str()->check(CLI::Range(0.1, 3600.0));
    cmd->add_option("--speed", args->speed_mm_s, "peak anatomy speed, mm/s")->capture_default_str()->check(CLI::Range(0.0, 1000.0));
    cmd->add_option("--rotation-rate", args->angular_deg_s, "peak anatomy rotation rate, deg/s")->capture_default_str()
        ->check(CLI::Range(0.0, 360.0));
    cmd->add_option("--stride", args->pixel_stride, "use every n-th AHAT pixel in u and v")->capture_default_str()
        ->check(CLI::Range(1, 8));
    cmd->add_option("--methods", args->methods, "methods to track with")->capture_default_str();
    cmd->add_option("--json", args->json, "write the results as JSON (keys: docs/benchmarks.md)");
    add_sensor_option(cmd, &args->sensor);
    cmd->add_option("--seed", args->seed, "sensor-noise seed")->capture_default_str();
    cmd->add_option("--grid-cell", args->grid_cell_factor, "surface-grid cell in model spacings (0: k-d tree only)")
        ->capture_default_str()->check(CLI::Range(0.0, 10.0));
    cmd->callback([args] { run_guarded("bench tracking", [&] { return run_bench_tracking(*args); }); });
}

}  // namespace easyreg::cli
