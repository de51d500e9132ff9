// easyreg bench icp-speed: the per-call cost of refinement and tracking updates (Google
// Benchmark) on a 5,000-point model and a ~5,000-point noisy camera-facing scene, beside
// Open3D's point-to-plane ICP on the same pair when it is built in.
#include <benchmark/benchmark.h>

#include <random>

#include "cli_common.hpp"
#include "easyreg/bench/icp_baselines.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/icp.hpp"

namespace easyreg::cli {
namespace {

struct SpeedCase {
    PointCloud model;          // model frame, 5,000 points
    PointCloud scene_camera;   // camera frame, noisy, the camera-facing half of an independent sample
    Pose T_camera_model;       // truth
};

const SpeedCase& speed_case() {
    static const SpeedCase c = [] {
        const TriangleMesh mesh = load_anatomy_mesh(bundled_data_dir() / "spine_lumbar_L1-L5_vhm.ply");
        SpeedCase s;
        s.model = prepare_model_from_mesh(mesh).cloud;
        SamplingParams sp;
        sp.points = 10000;
        sp.seed = 5;
        const PointCloud dense = prepare_model_from_mesh(mesh, sp).cloud;
        s.T_camera_model = Pose::Identity();
        s.T_camera_model.linear() = Eigen::AngleAxisd(2.0, Vec3(1, 0.3, 0.2).normalized()).toRotationMatrix();
        const Vec3 centre = bounding_box(s.model.points).center();
        s.T_camera_model.translation() = Vec3(20, -10, 500) - s.T_camera_model.linear() * centre;
        std::mt19937_64 rng(3);
        std::normal_distribution<double> noise(0.0, 0.5);
        for (std::size_t i = 0; i < dense.size(); ++i) {
            const Vec3 p = s.T_camera_model * dense.points[i];
            const Vec3 n = s.T_camera_model.linear() * dense.normals[i];
            if (n.dot(p) >= 0) continue;  // faces away from the camera
            s.scene_camera.points.push_back(p + Vec3(noise(rng), noise(rng), noise(rng)));
            s.scene_camera.normals.push_back(n);
        }
        return s;
    }();
    return c;
}

/// The true pose moved by `deg` about the model's centre and `mm` along a fixed direction.
Pose start_pose(const SpeedCase& c, double deg, double mm) {
    const Vec3 centre = c.T_camera_model * bounding_box(c.model.points).center();
    Pose d = Pose::Identity();
    d.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
    d.translation() = centre - d.linear() * centre + Vec3(1, -0.5, 0.7).normalized() * mm;
    return d * c.T_camera_model;
}

// arg 0: method; arg 1: start offset (0: a previous frame's, 0.7 deg / 2.2 mm; 1: a coarse
// global-registration pose, 3 deg / 3 mm); arg 2: surface grid on the model.
void BM_IcpRefine(benchmark::State& state) {
    const SpeedCase& c = speed_case();
    const auto method = all_icp_methods()[static_cast<std::size_t>(state.range(0))];
    const bool coarse = state.range(1) == 1;
    IcpTarget model(c.model);
    if (state.range(2)) model.build_surface_grid();
    const Pose start = coarse ? start_pose(c, 3.0, 3.0) : start_pose(c, 0.7, 2.2);
    const IcpParams params = !coarse ? tracking_params(method)
                             : method == IcpMethod::robust_point_to_plane ? refinement_params() : params_for(method);
    RefineResult r;
    for (auto _ : state) {
        r = refine(model, c.scene_camera, start, params);
        benchmark::DoNotOptimize(r.T_camera_model);
    }
    const Vec3 centre = bounding_box(c.model.points).center();
    state.counters["iterations"] = r.iterations;
    state.counters["err_mm"] = (r.T_camera_model * centre - c.T_camera_model * centre).norm();
    state.counters["scene_points"] = static_cast<double>(c.scene_camera.size());
    state.SetLabel(method_name(method) + (coarse ? " from coarse" : " tracking update") +
                   (state.range(2) ? " +grid" : ""));
}
BENCHMARK(BM_IcpRefine)
    ->ArgNames({"method", "coarse", "grid"})
    ->Args({static_cast<int>(IcpMethod::robust_point_to_plane), 1, 0})
    ->Args({static_cast<int>(IcpMethod::robust_point_to_plane), 1, 1})
    ->Args({static_cast<int>(IcpMethod::fast_icp), 0, 0})
    ->Args({static_cast<int>(IcpMethod::fast_icp), 0, 1})
    ->Args({static_cast<int>(IcpMethod::fast_point_to_plane), 0, 1})
    ->Args({static_cast<int>(IcpMethod::robust_point_to_plane), 0, 1})
    ->Args({0, 0, 1})->Args({1, 0, 1})->Args({2, 0, 1})->Args({6, 0, 1})
    ->Unit(benchmark::kMillisecond);

void BM_IcpBaseline(benchmark::State& state) {
    const SpeedCase& c = speed_case();
    const auto names = bench::available_icp_baselines();
    const std::string name = names[static_cast<std::size_t>(state.range(0)) % names.size()];
    const bool coarse = state.range(1) == 1;
    const Pose start = coarse ? start_pose(c, 3.0, 3.0) : start_pose(c, 0.7, 2.2);
    bench::IcpBaselineResult r;
    bench::IcpBaselineParams p;
    p.max_pair_distance_mm = coarse ? 20.0 : 10.0;
    for (auto _ : state) {
        // Same direction as ours: scene points into the model frame, the model as target.
        r = bench::run_icp_baseline(name, c.model, c.scene_camera, start.inverse(), p);
        benchmark::DoNotOptimize(r.T_target_source);
    }
    const Pose est = r.T_target_source.inverse();
    const Vec3 centre = bounding_box(c.model.points).center();
    state.counters["err_mm"] = (est * centre - c.T_camera_model * centre).norm();
    state.SetLabel(name + (coarse ? " from coarse" : " tracking update"));
}
BENCHMARK(BM_IcpBaseline)
    ->ArgNames({"baseline", "coarse"})
    ->Apply([](benchmark::internal::Benchmark* b) {
        const auto names = bench::available_icp_baselines();
        for (std::size_t i = 0; i < names.size(); ++i)
            if (names[i] == "open3d_point_to_plane" || names[i] == "pcl_icp_normals")
                for (int coarse : {1, 0}) b->Args({static_cast<int>(i), coarse});
    })
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace easyreg::cli
