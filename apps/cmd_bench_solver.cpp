// easyreg bench solver: the TLS solver alone (Google Benchmark), on synthetic correspondence
// sets like the TEASER++ paper's: N correspondences on a 200 mm object, σ = 0.5 mm, a share
// of outliers.
#include <benchmark/benchmark.h>

#include <random>

#include "cli_common.hpp"
#include "easyreg/registration/tls_solver.hpp"

namespace easyreg::cli {
namespace {

struct Problem {
    std::vector<Vec3> src, dst;
};

Problem make_problem(int n, int outlier_percent, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> box(-100, 100);
    std::normal_distribution<double> noise(0, 0.5);
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(1.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Vec3(5, 10, 500);
    Problem p;
    const int outliers = n * outlier_percent / 100;
    for (int i = 0; i < n; ++i) {
        const Vec3 a(box(rng), box(rng), box(rng));
        p.src.push_back(a);
        p.dst.push_back(i < outliers ? T * Vec3(box(rng), box(rng), box(rng))
                                     : T * a + Vec3(noise(rng), noise(rng), noise(rng)));
    }
    return p;
}

void BM_TlsSolver(benchmark::State& state) {
    const Problem p = make_problem(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 7);
    TlsSolverParams params;  // ε = 3 mm
    int clique = 0;
    for (auto _ : state) {
        const TlsSolution s = solve_tls(p.src, p.dst, {}, params);
        clique = static_cast<int>(s.clique.size());
        benchmark::DoNotOptimize(s.T_dst_src);
    }
    state.counters["clique"] = clique;
}
BENCHMARK(BM_TlsSolver)
    ->ArgNames({"correspondences", "outlier_pct"})
    ->Args({1000, 95})
    ->Args({1000, 0})
    ->Args({1000, 99})
    ->Args({600, 90})
    ->Args({100, 90})
    ->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

/// Runs the Google Benchmark cases matching `filter`, with the user's --benchmark_* flags.
void add_google_benchmark_command(CLI::App& bench, const std::string& name, const std::string& help,
                                  const std::string& filter) {
    auto* cmd = bench.add_subcommand(name, help + " (Google Benchmark; extra --benchmark_* flags pass through, "
                                                "default: 5 repetitions, medians)");
    cmd->allow_extras();
    cmd->callback([cmd, name, filter] {
        run_guarded("bench " + name, [&] {
            std::vector<std::string> args{"easyreg bench " + name, "--benchmark_repetitions=5",
                                          "--benchmark_report_aggregates_only=true",
                                          "--benchmark_filter=" + filter};
            for (const auto& e : cmd->remaining()) args.push_back(e);
            std::vector<char*> argv;
            for (auto& s : args) argv.push_back(s.data());
            int argc = static_cast<int>(argv.size());
            benchmark::Initialize(&argc, argv.data());
            if (benchmark::ReportUnrecognizedArguments(argc, argv.data())) return static_cast<int>(kUsage);
            benchmark::RunSpecifiedBenchmarks();
            benchmark::Shutdown();
            return static_cast<int>(kOk);
        });
    });
}

}  // namespace

void register_bench_solver(CLI::App& bench) {
    add_google_benchmark_command(bench, "solver", "The TLS solver alone", "BM_TlsSolver");
    add_google_benchmark_command(bench, "icp-speed",
                                 "Refinement and tracking-update cost on a 5,000-point model and scene, beside "
                                 "the library ICPs",
                                 "BM_Icp");
}

}  // namespace easyreg::cli
