// easyreg eval depth-accuracy REC: the paper's retro-reflective reference method for AHAT depth
// accuracy, per tape patch and frame (docs/calibration.md).
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "bench_common.hpp"
#include "cli_common.hpp"
#include "easyreg/core/depth_accuracy.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/recording.hpp"
#include "svg_plot.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct EvalArgs {
    std::string recording, json, plot;
    double radius_mm = 20.0, tape_min_ab = 5000.0;
};

/// A patch seen in several frames: the frames' patches whose centres lie within 15 mm.
struct PatchTrack {
    Vec3 centre_mm;
    std::vector<double> delta_mm, medians;
};

int run_depth_accuracy(const EvalArgs& a) {
    RecordingReader reader(a.recording);
    DepthAccuracyParams p;
    p.radius_mm = a.radius_mm;
    p.tape_min_ab = a.tape_min_ab;
    nlohmann::json frames = nlohmann::json::array();
    std::vector<PatchTrack> tracks;
    int index = 0;
    std::cout << std::fixed << std::setprecision(2) << "frame  patch  centre (mm)                 n     median   IQR (mm)\n";
    while (auto rec = reader.next()) {
        const auto patches = evaluate_depth_accuracy(rec->frame, reader.camera(), p);
        nlohmann::json fj = {{"frame", index}, {"sequence", rec->frame.sequence}, {"patches", nlohmann::json::array()}};
        for (std::size_t k = 0; k < patches.size(); ++k) {
            const auto& pa = patches[k];
            fj["patches"].push_back({{"centre_mm", {pa.centre_mm.x(), pa.centre_mm.y(), pa.centre_mm.z()}},
                                     {"tape_pixels", pa.tape_pixels}, {"plane_rmse_mm", pa.plane_rmse_mm},
                                     {"n", pa.delta_mm.size()}, {"median_mm", pa.median_mm}, {"mean_mm", pa.mean_mm},
                                     {"q1_mm", pa.q1_mm}, {"q3_mm", pa.q3_mm}});
            std::cout << std::setw(5) << index << std::setw(7) << k << "  (" << std::setw(7) << pa.centre_mm.x() << ", "
                      << std::setw(7) << pa.centre_mm.y() << ", " << std::setw(7) << pa.centre_mm.z() << ")" << std::setw(7)
                      << pa.delta_mm.size() << std::setw(9) << pa.median_mm << "   " << pa.q1_mm << " .. " << pa.q3_mm << "\n";
            auto it = std::find_if(tracks.begin(), tracks.end(),
                                   [&](const PatchTrack& t) { return (t.centre_mm - pa.centre_mm).norm() < 15.0; });
            if (it == tracks.end()) it = tracks.insert(tracks.end(), PatchTrack{pa.centre_mm, {}, {}});
            it->delta_mm.insert(it->delta_mm.end(), pa.delta_mm.begin(), pa.delta_mm.end());
            it->medians.push_back(pa.median_mm);
        }
        frames.push_back(fj);
        ++index;
    }
    if (index == 0) throw InputError(a.recording + ": no intact frames");
    if (tracks.empty())
        throw InputError(a.recording + ": no retro-reflective patch found (active brightness >= " +
                         std::to_string(a.tape_min_ab) + ", at least 20 pixels, flat); see --tape-min-ab");
    nlohmann::json summary = nlohmann::json::array();
    std::vector<PlotSeries> cdfs;
    std::cout << "per patch over all frames:\n";
    for (std::size_t k = 0; k < tracks.size(); ++k) {
        const auto& t = tracks[k];
        const double med = median(t.delta_mm), q1 = quantile(t.delta_mm, 0.25), q3 = quantile(t.delta_mm, 0.75);
        double mean = 0;
        for (double d : t.delta_mm) mean += d / static_cast<double>(t.delta_mm.size());
        summary.push_back({{"centre_mm", {t.centre_mm.x(), t.centre_mm.y(), t.centre_mm.z()}}, {"frames", t.medians.size()},
                           {"n", t.delta_mm.size()}, {"median_mm", med}, {"mean_mm", mean}, {"q1_mm", q1}, {"q3_mm", q3}});
        std::cout << "  patch " << k << " at (" << t.centre_mm.x() << ", " << t.centre_mm.y() << ", " << t.centre_mm.z()
                  << ") mm: median " << med << " mm (mean " << mean << "), IQR " << q1 << " .. " << q3 << " mm, n " << t.delta_mm.size()
                  << " over " << t.medians.size() << " frames\n";
        PlotSeries s;
        s.name = "patch " + std::to_string(k);
        std::vector<double> d = t.delta_mm;
        std::sort(d.begin(), d.end());
        const std::size_t step = std::max<std::size_t>(1, d.size() / 200);
        for (std::size_t i = 0; i < d.size(); i += step) {
            s.x.push_back(d[i]);
            s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(d.size()));
        }
        cdfs.push_back(std::move(s));
    }
    const nlohmann::json out = {{"recording", std::filesystem::path(a.recording).filename().string()},
                                {"radius_mm", a.radius_mm}, {"tape_min_ab", a.tape_min_ab},
                                {"frames", frames}, {"patches", summary}};
    if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(out, 2) << "\n"; });
    if (!a.plot.empty()) {
        PlotSpec spec{"AHAT depth error around retro-reflective patches", "point-to-plane error δ (mm, > 0 reads far)",
                      "cumulative share of points", false, 1};
        const std::string svg = render_svg(spec, {PlotPanel{"distribution per patch", cdfs}});
        write_file_atomically(a.plot, [&](std::ostream& os) { os << svg; });
    }
    return kOk;
}

}  // namespace

void register_eval(CLI::App& app) {
    auto* eval = app.add_subcommand("eval", "Sensor evaluations (docs/calibration.md)");
    eval->require_subcommand(1);
    auto args = std::make_shared<EvalArgs>();
    auto* cmd = eval->add_subcommand("depth-accuracy", "AHAT depth error against retro-reflective reference patches: "
                                                       "per patch and frame, δ median, IQR and n");
    cmd->add_option("recording", args->recording, "AHAT recording (.ereg) of a surface with tape patches")
        ->required()->check(CLI::ExistingFile);
    cmd->add_option("--radius-mm", args->radius_mm, "surrounding points within this of a patch's edge")
        ->capture_default_str()->check(CLI::Range(1.0, 500.0));
    cmd->add_option("--tape-min-ab", args->tape_min_ab, "active brightness at or above which a pixel is tape")
        ->capture_default_str()->check(CLI::Range(1.0, 65535.0));
    cmd->add_option("--json", args->json, "write every patch and frame as JSON");
    cmd->add_option("--plot", args->plot, "write the error distributions as SVG");
    cmd->callback([args] { run_guarded("eval depth-accuracy", [&] { return run_depth_accuracy(*args); }); });
}

}  // namespace easyreg::cli
