#include "bench_session_suite.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/sim/scenario_suite.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

constexpr double kRegisteredWithinS = 1.0, kMaxMedianMm = 1.0, kMaxMedianDeg = 0.5;

/// One anatomy × scenario over the runs: medians over the runs, except `registered_runs`,
/// `first_tracking_s` (the slowest run), `wrong_but_tracking` and the `_worst_run` medians
/// (the worst run: each run draws the sensor afresh, and a median over draws hides a bad one).
struct SuiteRow {
    std::string mesh, scenario;
    int runs = 0, registered_runs = 0;
    double first_tracking_s = NAN;
    double translation_median_mm = NAN, translation_p95_mm = NAN, rotation_median_deg = NAN, rotation_p95_deg = NAN;
    double translation_median_mm_worst_run = NAN, rotation_median_deg_worst_run = NAN;
    double lost_frames = NAN, recoveries = NAN, latency_median_ms = NAN, latency_p99_ms = NAN;
    std::size_t wrong_but_tracking = 0;
    std::string top_reason;  ///< the commonest not-tracking reason over the runs, with its count
    int correction_refused_runs = 0;   ///< runs whose tool points fitted a refused correction
    std::string correction_refusal;    ///< the first refusal's message
    double correction_reduction = NAN; ///< median over the runs that adopted theirs
    std::vector<std::string> failures;
};

/// One session of a row: its report and what became of the correction its tool points fitted.
struct SuiteRun {
    session::SessionReport report;
    std::optional<double> correction_reduction;  ///< correction_applied
    std::optional<std::string> correction_failed;  ///< correction_failed
};

/// The session's STATUS texts say whether the correction was adopted: a refused one leaves the
/// row running on an uncorrected (or the previous run's) surface, which its figures alone hide.
SuiteRun run_of(const net::SimulatedSession& s) {
    SuiteRun run{session::score_session(s.frames, s.context), std::nullopt, std::nullopt};
    for (const auto& text : s.status) {
        const auto j = parse_json_or_discarded(text);
        if (!j.is_object()) continue;
        const std::string event = j.value("event", "");
        if (event == "correction_applied") run.correction_reduction = j.value("reduction", std::nan("")), run.correction_failed.reset();
        if (event == "correction_failed") run.correction_failed = j.value("message", std::string("refused")), run.correction_reduction.reset();
    }
    return run;
}

double value_or_nan(const std::optional<double>& v) { return v ? *v : NAN; }

/// The largest finite value; NaN when none is (no run tracked).
double worst_of(const std::vector<double>& v) {
    double worst = NAN;
    for (double x : v)
        if (std::isfinite(x) && !(x <= worst)) worst = x;
    return worst;
}

double median_of(const std::vector<double>& v) {
    std::vector<double> finite;
    for (double x : v)
        if (std::isfinite(x)) finite.push_back(x);
    return finite.size() == v.size() && !v.empty() ? median(finite) : NAN;
}

SuiteRow summarise(const std::string& mesh, const std::string& scenario, const std::vector<SuiteRun>& runs) {
    SuiteRow row{mesh, scenario};
    row.runs = static_cast<int>(runs.size());
    std::vector<double> first, tm, tp, rm, rp, lost, rec, lm, lp, reduction;
    std::map<std::string, int> reasons;
    for (const auto& run : runs) {
        if (run.correction_failed) {
            if (row.correction_refused_runs++ == 0) row.correction_refusal = *run.correction_failed;
        } else if (run.correction_reduction) {
            reduction.push_back(*run.correction_reduction);
        }
        const session::SessionReport& r = run.report;
        const auto ft = r.registration.first_tracking_s;
        if (ft) ++row.registered_runs;
        first.push_back(value_or_nan(ft));
        tm.push_back(value_or_nan(r.translation_error_mm.median));
        tp.push_back(value_or_nan(r.translation_error_mm.p95));
        rm.push_back(value_or_nan(r.rotation_error_deg.median));
        rp.push_back(value_or_nan(r.rotation_error_deg.p95));
        lost.push_back(static_cast<double>(r.lost_frames));
        rec.push_back(static_cast<double>(r.recoveries));
        lm.push_back(value_or_nan(r.latency_ms.median));
        lp.push_back(value_or_nan(r.latency_ms.p99));
        row.wrong_but_tracking = std::max(row.wrong_but_tracking, r.wrong_but_tracking);
        for (const auto& [why, n] : r.not_tracking_reasons) reasons[why] += n;
    }
    row.first_tracking_s = row.registered_runs == row.runs ? *std::max_element(first.begin(), first.end()) : NAN;
    row.translation_median_mm = median_of(tm);
    row.translation_p95_mm = median_of(tp);
    row.rotation_median_deg = median_of(rm);
    row.rotation_p95_deg = median_of(rp);
    row.translation_median_mm_worst_run = worst_of(tm);
    row.rotation_median_deg_worst_run = worst_of(rm);
    row.lost_frames = median(lost);
    row.recoveries = median(rec);
    row.latency_median_ms = median_of(lm);
    row.latency_p99_ms = median_of(lp);
    if (!reduction.empty()) row.correction_reduction = median(reduction);
    int top = 0;
    for (const auto& [why, n] : reasons)
        if (n > top) {
            top = n;
            row.top_reason = why + " " + std::to_string(n);
        }
    if (row.registered_runs < row.runs || !(row.first_tracking_s <= kRegisteredWithinS))
        row.failures.push_back("registered within 1 s");
    if (!(row.translation_median_mm <= kMaxMedianMm)) row.failures.push_back("median <= 1.0 mm");
    if (!(row.rotation_median_deg <= kMaxMedianDeg)) row.failures.push_back("median <= 0.5 deg");
    if (row.wrong_but_tracking > 0) row.failures.push_back("no wrong-but-tracking");
    if (row.correction_refused_runs > 0) row.failures.push_back("correction adopted");
    return row;
}

nlohmann::json row_json(const SuiteRow& r) {
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
    return {{"mesh", r.mesh},
            {"scenario", r.scenario},
            {"runs", r.runs},
            {"registered_runs", r.registered_runs},
            {"first_tracking_s_max", num(r.first_tracking_s)},
            {"translation_median_mm", num(r.translation_median_mm)},
            {"translation_p95_mm", num(r.translation_p95_mm)},
            {"rotation_median_deg", num(r.rotation_median_deg)},
            {"rotation_p95_deg", num(r.rotation_p95_deg)},
            {"translation_median_mm_worst_run", num(r.translation_median_mm_worst_run)},
            {"rotation_median_deg_worst_run", num(r.rotation_median_deg_worst_run)},
            {"lost_frames", num(r.lost_frames)},
            {"recoveries", num(r.recoveries)},
            {"wrong_but_tracking_max", r.wrong_but_tracking},
            {"latency_median_ms", num(r.latency_median_ms)},
            {"latency_p99_ms", num(r.latency_p99_ms)},
            {"top_not_tracking_reason", r.top_reason},
            {"correction_refused_runs", r.correction_refused_runs},
            {"correction_refusal", r.correction_refusal.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.correction_refusal)},
            {"correction_reduction_median", num(r.correction_reduction)},
            {"meets_targets", r.failures.empty()},
            {"failed_targets", r.failures}};
}

std::string fixed(double v, int digits) {
    if (!std::isfinite(v)) return "-";
    std::ostringstream s;
    s << std::fixed << std::setprecision(digits) << v;
    return s.str();
}

void print_row(const SuiteRow& r) {
    std::cout << std::left << std::setw(30) << r.mesh << std::setw(10) << r.scenario << std::right << std::setw(4)
              << (std::to_string(r.registered_runs) + "/" + std::to_string(r.runs)) << std::setw(7)
              << fixed(r.first_tracking_s, 2) << std::setw(13)
              << (fixed(r.translation_median_mm, 3) + "/" + fixed(r.translation_p95_mm, 2)) << std::setw(12)
              << (fixed(r.rotation_median_deg, 2) + "/" + fixed(r.rotation_p95_deg, 2)) << std::setw(13)
              << (fixed(r.translation_median_mm_worst_run, 2) + "/" + fixed(r.rotation_median_deg_worst_run, 2)) << std::setw(9)
              << (fixed(r.lost_frames, 0) + "/" + fixed(r.recoveries, 0)) << std::setw(6) << r.wrong_but_tracking
              << std::setw(12) << (fixed(r.latency_median_ms, 1) + "/" + fixed(r.latency_p99_ms, 1)) << "  "
              << (r.failures.empty() ? "ok" : "FAIL") << (r.top_reason.empty() ? "" : "  (" + r.top_reason + ")") << "\n";
    if (r.correction_refused_runs > 0)
        std::cout << "    the depth correction was refused in " << r.correction_refused_runs << " of " << r.runs
                  << " runs: " << r.correction_refusal << "\n";
    std::cout << std::flush;
}

/// `runs` sessions of one scenario against a server holding `model`. Each run draws the sensor
/// afresh (seed: the scenario's + run; its noise, the bias field across the surface, the mixed
/// pixels) as well as the user's tool points: with the sensor drawn once, every run had met the
/// same bias field, and one draw of it had set a row's figures (docs/benchmarks.md).
std::vector<SuiteRun> play(net::Server& server, const TriangleMesh& mesh, const sim::Scenario& scenario,
                           const PointCloud& model, const std::shared_ptr<const CameraModel>& camera, int runs) {
    std::vector<SuiteRun> reports;
    for (int run = 0; run < runs; ++run) {
        sim::Scenario drawn = scenario;
        drawn.seed = scenario.seed + static_cast<std::uint64_t>(run);
        const sim::Simulator simulator(mesh, *camera, drawn);
        net::SimulatedHeadsetOptions o;
        o.port = server.port();
        o.seed = 7 + static_cast<std::uint64_t>(run);
        const auto s = net::run_simulated_headset(simulator, model, *camera, camera, o);
        reports.push_back(run_of(s));
    }
    return reports;
}

}  // namespace

int run_session_suite(const SessionSuiteArgs& a) {
    std::vector<std::pair<std::string, std::string>> skipped;
    const std::vector<BenchMesh> meshes = load_bench_meshes(a.meshes, &skipped);
    const std::vector<std::string> names = a.scenarios.empty() ? sim::suite_scenario_names() : a.scenarios;
    std::shared_ptr<const CameraModel> camera = load_camera_or_default("");
    spdlog::set_level(spdlog::level::warn);  // the server's status lines would drown the table
    std::cout << std::left << std::setw(30) << "anatomy" << std::setw(10) << "scenario" << std::right << std::setw(4)
              << "reg" << std::setw(7) << "1st s" << std::setw(13) << "mm med/p95" << std::setw(12) << "deg med/p95"
              << std::setw(13) << "worst mm/deg" << std::setw(9) << "lost/rec" << std::setw(6) << "wrong" << std::setw(12) << "lat ms" << "\n";
    nlohmann::json rows = nlohmann::json::array();
    int failed = 0;
    for (const auto& m : meshes) {
        const PointCloud model = prepare_model_from_mesh(m.mesh).cloud;
        TrackingPipeline pipeline(model, camera);
        session::SessionCore core(pipeline);
        net::ServerConfig config;
        config.port = 0;
        config.model_points = static_cast<std::uint32_t>(model.size());
        net::Server server(config, core);
        server.start();
        for (const auto& name : names) {
            sim::NamedScenario ns = sim::suite_scenario(name, m.mesh);
            if (!a.sensor.empty()) ns.scenario.sensor = sim::sensor_preset(a.sensor);
            const SuiteRow row = summarise(m.name, name, play(server, m.mesh, ns.scenario, model, camera, a.runs));
            print_row(row);
            rows.push_back(row_json(row));
            failed += row.failures.empty() ? 0 : 1;
        }
        server.stop();
    }
    std::cout << rows.size() - failed << " of " << rows.size() << " anatomy x scenario rows meet every target (registered "
              << "within 1 s in every run, median <= 1.0 mm / 0.5 deg, no wrong-but-tracking pose, the depth correction "
              << "adopted); medians over " << a.runs
              << " runs\n";
    for (const auto& [name, why] : skipped) std::cout << "skipped " << name << ": " << why << "\n";
    if (!a.json.empty()) {
        nlohmann::json out = {{"runs", a.runs}, {"rows", rows}, {"skipped", nlohmann::json::array()}};
        for (const auto& [name, why] : skipped) out["skipped"].push_back({{"mesh", name}, {"why", why}});
        write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    }
    return failed == 0 ? kOk : kFailed;
}

}  // namespace easyreg::cli
