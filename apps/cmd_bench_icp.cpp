// easyreg bench icp: the paper's local-registration benchmark ("Simulation Experiment") — our
// ICP family beside PCL's and Open3D's ICPs on the same pairs, with the composite scores.
#include <algorithm>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/bench/icp_baselines.hpp"
#include "easyreg/bench/icp_pairs.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/icp.hpp"
#include "svg_plot.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct BenchIcpArgs {
    std::vector<std::string> meshes;
    bool quick = false;
    std::string json, plot;
    std::uint64_t seed = 1;
    int points = 8000;
    int pairs_per_condition = 1;
    bool baselines = true;
    std::vector<std::string> only;  // method names to run (empty: all)
};

struct Condition {
    double sigma, overlap, rotation;
};

struct Sample {
    Condition c;
    double rmse_mm, time_ms;
};

std::string key(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
}

struct Protocol {
    std::vector<double> sigmas, overlaps, rotations;
    std::size_t max_meshes;
};

Protocol protocol_for(bool quick) {
    if (quick) return {{0.33}, {0.2, 0.6}, {0, 30, 60}, 2};
    Protocol p{{0.33, 1.0}, {0.2, 0.6}, {}, 1000};
    for (int r = 0; r <= 100; r += 10) p.rotations.push_back(r);
    return p;
}

using Results = std::map<std::string, std::vector<Sample>>;  // method → samples

void run_pair(const bench::IcpPair& pair, const Condition& c, const std::vector<std::string>& baselines,
              const std::vector<IcpMethod>& ours, Results& res) {
    const auto t0 = std::chrono::steady_clock::now();
    const IcpTarget target(pair.target);  // ours: built once per static cloud
    const double setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    for (IcpMethod m : ours) {
        const IcpResult r = icp(target, pair.source, Pose::Identity(), params_for(m));
        // Timed with the target's tree build, as a library call builds its own.
        res[method_name(m)].push_back(
            {c, bench::rmse_against_truth(pair.source, r.T_target_source, pair.T_target_source_true), r.time_ms + setup_ms});
    }
    for (const auto& name : baselines) {
        const auto r = bench::run_icp_baseline(name, pair.target, pair.source, Pose::Identity());
        res[name].push_back({c, bench::rmse_against_truth(pair.source, r.T_target_source, pair.T_target_source_true), r.time_ms});
    }
}

template <class Pred>
std::pair<double, double> medians(const std::vector<Sample>& s, Pred keep) {
    std::vector<double> e, t;
    for (const auto& x : s)
        if (keep(x.c)) e.push_back(x.rmse_mm), t.push_back(x.time_ms);
    return {median(e), median(t)};
}

nlohmann::json summarise(const Results& res, const Protocol& p) {
    nlohmann::json out;
    // Scores per (noise, overlap) condition set, as the paper scores each overlap; then averaged.
    std::map<std::string, std::vector<double>> reg_scores, track_scores;
    for (double s : p.sigmas)
        for (double o : p.overlaps) {
            auto keep = [&](const Condition& c) { return c.sigma == s && c.overlap == o; };
            double e_max = 0, t_max = 0;
            std::map<std::string, std::pair<double, double>> med;
            for (const auto& [name, samples] : res) {
                med[name] = medians(samples, keep);
                e_max = std::max(e_max, med[name].first);
                t_max = std::max(t_max, med[name].second);
            }
            for (const auto& [name, m] : med) {
                const double rs = bench::composite_score(m.first, e_max, m.second, t_max, 0.7);
                const double ts = bench::composite_score(m.first, e_max, m.second, t_max, 0.15);
                reg_scores[name].push_back(rs);
                track_scores[name].push_back(ts);
                auto& cj = out["methods"][name]["conditions"]["sigma_" + key(s)]["overlap_" + key(o)];
                cj = {{"median_rmse_mm", m.first}, {"median_time_ms", m.second}, {"registration_score", rs},
                      {"tracking_score", ts}};
                for (double r : p.rotations) {
                    auto kr = [&](const Condition& c) { return keep(c) && c.rotation == r; };
                    cj["rmse_by_rotation_mm"][key(r)] = medians(res.at(name), kr).first;
                }
            }
        }
    for (const auto& [name, samples] : res) {
        auto all = [](const Condition&) { return true; };
        auto near = [](const Condition& c) { return c.rotation <= 40 && c.overlap == 0.6; };
        const auto [e, t] = medians(samples, all);
        auto& m = out["methods"][name];
        m["median_rmse_mm"] = e;
        m["median_time_ms"] = t;
        m["median_rmse_mm_up_to_40deg_overlap_0.6"] = medians(samples, near).first;
        auto mean = [](const std::vector<double>& v) {
            double s = 0;
            for (double x : v) s += x;
            return v.empty() ? 0.0 : s / v.size();
        };
        m["registration_score"] = mean(reg_scores[name]);
        m["tracking_score"] = mean(track_scores[name]);
        m["pairs"] = samples.size();
    }
    return out;
}

void print_table(const nlohmann::json& out) {
    std::vector<std::pair<double, std::string>> order;
    for (const auto& [name, m] : out["methods"].items()) order.emplace_back(-m["registration_score"].get<double>(), name);
    std::sort(order.begin(), order.end());
    std::cout << std::left << std::setw(24) << "method" << std::right << std::setw(12) << "RMSE mm" << std::setw(14)
              << "<=40deg,60%" << std::setw(11) << "time ms" << std::setw(11) << "reg score" << std::setw(12)
              << "track score" << "\n";
    for (const auto& [neg, name] : order) {
        const auto& m = out["methods"][name];
        std::cout << std::left << std::setw(24) << name << std::right << std::fixed << std::setprecision(3)
                  << std::setw(12) << m["median_rmse_mm"].get<double>() << std::setw(14)
                  << m["median_rmse_mm_up_to_40deg_overlap_0.6"].get<double>() << std::setprecision(2) << std::setw(11)
                  << m["median_time_ms"].get<double>() << std::setprecision(1) << std::setw(11)
                  << m["registration_score"].get<double>() << std::setw(12) << m["tracking_score"].get<double>()
                  << "\n";
    }
}

std::string plot_svg(const nlohmann::json& out, const Protocol& p) {
    std::vector<PlotPanel> panels;
    for (double s : p.sigmas)
        for (double o : p.overlaps) {
            PlotPanel panel{"noise " + key(s) + " mm, overlap " + key(100 * o) + " %", {}};
            for (const auto& [name, m] : out["methods"].items()) {
                const bool library = name.rfind("pcl_", 0) == 0 || name.rfind("open3d_", 0) == 0;
                PlotSeries ser{name, {}, {}, library};
                const auto& byr = m["conditions"]["sigma_" + key(s)]["overlap_" + key(o)]["rmse_by_rotation_mm"];
                for (double r : p.rotations) {
                    ser.x.push_back(r);
                    ser.y.push_back(byr[key(r)].get<double>());
                }
                panel.series.push_back(std::move(ser));
            }
            panels.push_back(std::move(panel));
        }
    return render_svg({"ICP methods: median RMSE against the true transform (dashed: PCL, Open3D)",
                       "relative rotation (deg)",
                       "median RMSE (mm)", true, 2},
                      panels);
}

int run_bench_icp(const BenchIcpArgs& a) {
    const Protocol p = protocol_for(a.quick);
    std::vector<IcpMethod> ours;
    for (IcpMethod m : all_icp_methods())
        if (a.only.empty() || std::count(a.only.begin(), a.only.end(), method_name(m))) ours.push_back(m);
    std::vector<std::string> baselines;
    if (a.baselines)
        for (const auto& b : bench::available_icp_baselines())
            if (a.only.empty() || std::count(a.only.begin(), a.only.end(), b)) baselines.push_back(b);
    for (const auto& name : a.only) {
        const bool known = std::any_of(ours.begin(), ours.end(), [&](IcpMethod m) { return method_name(m) == name; }) ||
                           std::count(baselines.begin(), baselines.end(), name);
        if (known) continue;
        static const std::vector<std::string> kAllBaselines{"pcl_icp", "pcl_icp_normals", "pcl_gicp",
                                                           "open3d_point_to_point", "open3d_point_to_plane",
                                                           "open3d_gicp"};
        if (std::count(kAllBaselines.begin(), kAllBaselines.end(), name))
            std::cerr << "bench icp: " << name << " is not available (" << (a.baselines ? "built without Open3D" : "--no-baselines")
                      << "); skipped\n";
        else
            throw UsageError("unknown method '" + name + "' in --methods");
    }
    if (ours.empty() && baselines.empty()) throw UsageError("--methods matched no method");
    std::vector<std::pair<std::string, std::string>> skipped;
    std::vector<BenchMesh> meshes = load_bench_meshes(a.meshes, &skipped);
    if (meshes.size() > p.max_meshes) meshes.resize(p.max_meshes);

    Results res;
    const std::size_t total = meshes.size() * p.sigmas.size() * p.overlaps.size() * p.rotations.size() *
                              static_cast<std::size_t>(a.pairs_per_condition);
    std::size_t done = 0;
    std::uint64_t pair_seed = a.seed * 100000;
    for (const auto& bm : meshes) {
        SamplingParams sp;
        sp.points = a.points;
        const PointCloud global = prepare_model_from_mesh(bm.mesh, sp).cloud;
        sp.seed = 2;  // an independent sample: no source point coincides with a target point
        const PointCloud second = prepare_model_from_mesh(bm.mesh, sp).cloud;
        for (double s : p.sigmas)
            for (double o : p.overlaps)
                for (double r : p.rotations)
                    for (int k = 0; k < a.pairs_per_condition; ++k) {
                        bench::IcpPairSpec spec;
                        spec.noise_sigma_mm = s;
                        spec.overlap = o;
                        spec.rotation_deg = r;
                        spec.seed = ++pair_seed;
                        run_pair(bench::make_icp_pair(global, second, spec), {s, o, r}, baselines, ours, res);
                        std::cerr << "\rpairs " << ++done << "/" << total << " (" << bm.name << ")" << std::flush;
                    }
    }
    std::cerr << "\n";
    nlohmann::json out = summarise(res, p);
    out["config"] = {{"points", a.points}, {"partial_fraction", 0.5}, {"sigmas_mm", p.sigmas},
                     {"overlaps", p.overlaps}, {"rotations_deg", p.rotations}, {"max_translation_mm", 5.0},
                     {"pairs_per_condition", a.pairs_per_condition}, {"seed", a.seed}, {"quick", a.quick},
                     {"max_iterations", 50}, {"max_pair_distance_mm", 20.0}};
    for (const auto& bm : meshes) out["meshes"].push_back(bm.name);
    for (const auto& [name, why] : skipped) out["skipped"][name] = why;
    print_table(out);
    if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    if (!a.plot.empty()) write_file_atomically(a.plot, [&](std::ostream& os) { os << plot_svg(out, p); });
    return kOk;
}

}  // namespace

void register_bench_icp(CLI::App& bench) {
    auto args = std::make_shared<BenchIcpArgs>();
    args->meshes = {bundled_data_dir().string()};
    auto* cmd = bench.add_subcommand("icp", "The paper's local-registration benchmark: our ICP family and PCL's/"
                                            "Open3D's on partial noisy pairs of every anatomy mesh, with scores");
    cmd->add_option("--meshes", args->meshes, "anatomy meshes in mm: folders (every .ply/.stl/.obj) or files")
        ->capture_default_str()->check(CLI::ExistingPath);
    cmd->add_flag("--quick", args->quick, "the first 2 meshes, noise 0.33 mm, rotations 0, 30, 60 deg (under a minute)");
    cmd->add_option("--json", args->json, "write the results as JSON (keys: docs/benchmarks.md)");
    cmd->add_option("--plot", args->plot, "write RMSE vs rotation per method as an SVG chart");
    cmd->add_option("--seed", args->seed, "seed for cuts, axes and noise")->capture_default_str();
    cmd->add_option("--points", args->points, "points in each anatomy's global set")->capture_default_str()
        ->check(CLI::Range(500, 200000));
    cmd->add_option("--pairs", args->pairs_per_condition, "pairs per mesh and condition")->capture_default_str()
        ->check(CLI::Range(1, 1000));
    cmd->add_option("--methods", args->only, "run only these methods (names as in the table)");
    cmd->add_flag("!--no-baselines", args->baselines, "skip the PCL and Open3D rows");
    cmd->callback([args] { run_guarded("bench icp", [&] { return run_bench_icp(*args); }); });
}

}  // namespace easyreg::cli
