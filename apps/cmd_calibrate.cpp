// easyreg calibrate …: the calibration steps users run before surgery. Each writes a file
// `serve` and `replay` accept (docs/calibration.md).
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.hpp"
#include "easyreg/camera_fov.hpp"
#include "easyreg/camera_io.hpp"
#include "easyreg/depth_correction.hpp"
#include "easyreg/depth_correction_io.hpp"
#include "easyreg/errors.hpp"
#include "easyreg/file_util.hpp"
#include "easyreg/frame_cloud.hpp"
#include "easyreg/recording.hpp"

namespace easyreg::cli {
namespace {

struct FovArgs {
    std::string camera, json;
};

int run_fov(const FovArgs& a) {
    const auto camera = load_camera(a.camera);
    const FieldOfView f = field_of_view(*camera);
    std::cout << std::fixed << std::setprecision(1) << f.horizontal_deg << " x " << f.vertical_deg
              << " deg (horizontal x vertical, " << camera->kind() << " " << camera->width() << "x" << camera->height()
              << ", optical axis at pixel " << f.axis_u << "," << f.axis_v << ")\n";
    if (!a.json.empty()) {
        const nlohmann::json j = {{"horizontal_deg", f.horizontal_deg}, {"vertical_deg", f.vertical_deg},
                                  {"axis_pixel", {f.axis_u, f.axis_v}}, {"model", camera->kind()},
                                  {"width", camera->width()}, {"height", camera->height()}};
        write_file_atomically(a.json, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
    }
    return kOk;
}

struct DepthCorrectionArgs {
    std::string recording, tool_points, region, output;
    int frames = 10, stride = 1;
    double max_pair_distance_mm = 15.0;
};

Region parse_region(const std::string& text) {
    if (text.empty()) return {};
    std::string s = text;
    for (char& c : s)
        if (c == ',') c = ' ';
    std::istringstream in(s);
    double x, y, z, r;
    std::string extra;
    if (!(in >> x >> y >> z >> r) || (in >> extra) || !(r > 0))
        throw UsageError("--region '" + text + "': expected X,Y,Z,RADIUS in mm (camera frame), radius > 0");
    return SphereRegion{Vec3(x, y, z), r};
}

/// The measured surface: the first `frames` frames of the recording, as camera-frame points.
PointCloud measured_cloud(const std::string& path, int frames, int stride) {
    RecordingReader reader(path);
    FrameCloudParams fp;
    fp.pixel_stride = stride;
    PointCloud all;
    int used = 0;
    while (used < frames) {
        const auto rec = reader.next();
        if (!rec) break;
        const FrameCloud fc = frame_to_cloud(rec->frame, reader.camera(), fp);
        all.points.insert(all.points.end(), fc.cloud.points.begin(), fc.cloud.points.end());
        ++used;
    }
    if (used == 0) throw InputError(path + ": no intact frames" + (reader.damage().any() ? " (" + reader.damage().describe() + ")" : ""));
    return all;
}

int run_depth_correction(const DepthCorrectionArgs& a) {
    const Region region = parse_region(a.region);
    const std::vector<Vec3> tool = read_tool_points_csv(a.tool_points);
    const PointCloud measured = measured_cloud(a.recording, a.frames, a.stride);
    DepthCorrectionParams p;
    p.max_pair_distance_mm = a.max_pair_distance_mm;
    DepthCorrectionFit fit;
    try {
        fit = fit_depth_correction(measured, tool, region, p);
    } catch (const std::invalid_argument& e) {
        throw InputError(a.tool_points + ": " + e.what());
    }
    // Outside the region: the error there, and what it would be if this region's correction
    // were applied there too (a region-specific correction need not carry over).
    std::vector<Vec3> outside_tool;
    PointCloud outside;
    for (const auto& L : tool)
        if (!region_contains(region, L)) outside_tool.push_back(L);
    for (const auto& x : measured.points)
        if (!region_contains(region, x)) outside.points.push_back(x);
    const PointErrors out_before = tool_point_errors(outside, outside_tool, p.max_pair_distance_mm);
    PointCloud outside_corrected = outside;
    for (auto& x : outside_corrected.points) x = fit.correction.T_corrected_measured * x;
    const PointErrors out_after = tool_point_errors(outside_corrected, outside_tool, p.max_pair_distance_mm);

    const Pose& T = fit.correction.T_corrected_measured;
    std::cout << std::fixed << std::setprecision(2) << "tool points: " << fit.tool_points << " in the region ("
              << fit.paired << " paired), " << outside_tool.size() << " outside\n"
              << "correction: " << T.translation().norm() << " mm, "
              << rotation_angle_deg(T.linear()) << " deg\n"
              << "inside the region: median error " << fit.before.median_mm() << " -> " << fit.after.median_mm()
              << " mm (" << std::setprecision(0) << 100 * fit.reduction << " % less)\n";
    if (!out_before.distance_mm.empty())
        std::cout << std::setprecision(2) << "outside it: median error " << out_before.median_mm()
                  << " mm uncorrected, " << out_after.median_mm() << " mm if this correction were applied there\n";
    save_depth_correction(a.output, fit);
    return kOk;
}

}  // namespace

void register_calibrate(CLI::App& app) {
    auto* cal = app.add_subcommand("calibrate", "Calibration steps before surgery (docs/calibration.md)");
    cal->require_subcommand(1);

    auto fov = std::make_shared<FovArgs>();
    auto* f = cal->add_subcommand("fov", "Horizontal x vertical field of view of a camera model");
    f->add_option("camera", fov->camera, "camera file: unit-ray table (.npy), .json or .ecam")
        ->required()->check(CLI::ExistingFile);
    f->add_option("--json", fov->json, "also write the result as JSON");
    f->callback([fov] { run_guarded("calibrate fov", [&] { return run_fov(*fov); }); });

    auto dc = std::make_shared<DepthCorrectionArgs>();
    auto* d = cal->add_subcommand("depth-correction",
                                  "Region-specific rigid depth correction from tool-traced ground-truth points");
    d->add_option("--recording", dc->recording, "AHAT recording (.ereg) of the surface the points were traced on")
        ->required()->check(CLI::ExistingFile);
    d->add_option("--tool-points", dc->tool_points, "CSV of x,y,z in mm, camera frame")->required()->check(CLI::ExistingFile);
    d->add_option("--region", dc->region, "X,Y,Z,RADIUS (mm, camera frame): where the correction applies; default everywhere");
    d->add_option("--frames", dc->frames, "frames of the recording that make up the measured surface")
        ->capture_default_str()->check(CLI::Range(1, 100000));
    d->add_option("--stride", dc->stride, "use every n-th pixel")->capture_default_str()->check(CLI::Range(1, 16));
    d->add_option("--max-pair-distance", dc->max_pair_distance_mm,
                  "a tool point farther than this (mm) from the measured surface is not used")
        ->capture_default_str()->check(CLI::Range(0.1, 1000.0));
    d->add_option("-o,--output", dc->output, "correction file (JSON) for serve/replay --correction")->required();
    d->callback([dc] { run_guarded("calibrate depth-correction", [&] { return run_depth_correction(*dc); }); });
}

}  // namespace easyreg::cli
