// easyreg calibrate …: the calibration steps users run before surgery. Each writes a file
// `serve` and `replay` accept (docs/calibration.md).
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/calibration/extrinsics.hpp"
#include "easyreg/calibration/intrinsics.hpp"
#include "easyreg/core/camera_fov.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/core/median_frame.hpp"
#include "easyreg/io/image_io.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/io/json_text.hpp"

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
        write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(j, 2) << "\n"; });
    }
    return kOk;
}

struct DepthCorrectionArgs {
    std::string recording, tool_points, region, output;
    int frames = 10;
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

/// Where a correction's movement is reported: the region's centre, or `fallback` (everywhere).
Vec3 region_centre(const Region& r, const Vec3& fallback) {
    if (const auto* s = std::get_if<SphereRegion>(&r)) return s->center_mm;
    if (const auto* b = std::get_if<BoxRegion>(&r)) return b->T_frame_box.translation();
    return fallback;
}

/// The measured surface: per pixel, the median valid depth over the first `frames` frames (a
/// still headset).
Frame median_recorded_frame(RecordingReader& reader, const std::string& path, int frames) {
    std::vector<Frame> read;
    while (static_cast<int>(read.size()) < frames) {
        const auto rec = reader.next();
        if (!rec) break;
        read.push_back(rec->frame);
    }
    if (read.empty())
        throw InputError(path + ": no intact frames" + (reader.damage().any() ? " (" + reader.damage().describe() + ")" : ""));
    return median_depth_frame(read);
}

int run_depth_correction(const DepthCorrectionArgs& a) {
    const Region region = parse_region(a.region);
    const std::vector<Vec3> tool = read_tool_points_csv(a.tool_points);
    RecordingReader reader(a.recording);
    const Frame frame = median_recorded_frame(reader, a.recording, a.frames);
    const CameraModel& camera = reader.camera();
    DepthCorrectionParams p;
    p.max_pair_distance_mm = a.max_pair_distance_mm;
    DepthCorrectionFit fit;
    try {
        // The server's fit for TOOL_POINTS, on the same kind of data: one way to pair and fit.
        fit = fit_depth_correction_along_rays(frame, camera, tool, region, p);
    } catch (const std::invalid_argument& e) {
        throw InputError(std::string(e.what()) + " (--tool-points " + a.tool_points + ", --recording " + a.recording +
                         (a.region.empty() ? "" : ", --region " + a.region) + ")");
    }
    // Outside the region: the error there, and what it would be if this region's correction
    // were applied there too (a region-specific correction need not carry over).
    std::vector<Vec3> outside_tool;
    for (const auto& L : tool)
        if (!region_contains(region, L)) outside_tool.push_back(L);
    const RayPairs outside = pair_tool_points_along_rays(frame, camera, outside_tool, {}, p.max_pair_distance_mm);
    PointErrors out_before, out_after;
    const Pose& T = fit.correction.T_corrected_measured;
    for (std::size_t i = 0; i < outside.tool.size(); ++i) {
        out_before.distance_mm.push_back((outside.measured[i] - outside.tool[i]).norm());
        out_after.distance_mm.push_back((T * outside.measured[i] - outside.tool[i]).norm());
    }
    const Vec3 centre = region_centre(region, tool.empty() ? Vec3::Zero() : Vec3(bounding_box(tool).center()));
    std::cout << std::fixed << std::setprecision(2) << "tool points: " << fit.tool_points << " in the region ("
              << fit.paired << " paired along their rays), " << outside_tool.size() << " outside\n"
              << "correction: moves the region's centre " << (T * centre - centre).norm()
              << " mm, turns " << rotation_angle_deg(T.linear()) << " deg\n"
              << "inside the region: median error " << fit.before.median_mm() << " -> " << fit.after.median_mm()
              << " mm (" << std::setprecision(0) << 100 * fit.reduction << " % less)\n";
    if (!out_before.distance_mm.empty())
        std::cout << std::setprecision(2) << "outside it: median error " << out_before.median_mm()
                  << " mm uncorrected, " << out_after.median_mm() << " mm if this correction were applied there\n";
    save_depth_correction(a.output, fit);
    return kOk;
}

struct IntrinsicsArgs {
    std::vector<std::string> images;
    std::string recording, board, camera_model = "pinhole", output, coverage, json;
    int every = 1;
    double square_mm = 0.0, eval_fraction = 0.3;
    bool fix_aspect_ratio = false;
    std::uint64_t seed = 1;
};

ChessboardSpec parse_board(const std::string& text, double square_mm) {
    ChessboardSpec b;
    char x = 0;
    std::istringstream in(text);
    std::string extra;
    if (!(in >> b.cols >> x >> b.rows) || (x != 'x' && x != 'X') || (in >> extra) || b.cols < 2 || b.rows < 2)
        throw UsageError("--board '" + text + "': expected COLSxROWS of inner corners, e.g. 9x6");
    b.square_mm = square_mm;
    return b;
}

std::vector<GrayImage> load_images(const IntrinsicsArgs& a) {
    std::vector<GrayImage> out;
    if (!a.recording.empty()) {
        RecordingReader reader(a.recording);
        for (int i = 0;; ++i) {
            const auto rec = reader.next();
            if (!rec) break;
            if (i % a.every != 0) continue;
            out.push_back(normalise_active_brightness(rec->frame.active_brightness, rec->frame.width, rec->frame.height,
                                                      "frame " + std::to_string(i)));
        }
        if (out.empty()) throw InputError(a.recording + ": no intact frames");
        return out;
    }
    std::vector<std::filesystem::path> files;
    for (const auto& in : a.images) {
        if (std::filesystem::is_directory(in)) {
            for (const auto& e : std::filesystem::directory_iterator(in)) {
                const std::string ext = lower_extension(e.path());
                if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff")
                    files.push_back(e.path());
            }
        } else {
            files.emplace_back(in);
        }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw InputError("--images: no images found");
    for (const auto& f : files) out.push_back(read_gray_image(f));
    return out;
}

int run_intrinsics(const IntrinsicsArgs& a) {
    if (a.images.empty() == a.recording.empty()) throw UsageError("give either --images or --recording");
    if (a.camera_model != "pinhole" && a.camera_model != "fisheye")
        throw UsageError("--camera-model " + a.camera_model + ": pinhole or fisheye");
    const ChessboardSpec board = parse_board(a.board, a.square_mm);
    const std::vector<GrayImage> images = load_images(a);
    IntrinsicsParams p;
    p.eval_fraction = a.eval_fraction;
    p.seed = a.seed;
    p.fix_aspect_ratio = a.fix_aspect_ratio;
    p.fisheye = a.camera_model == "fisheye";
    if (p.fisheye && a.fix_aspect_ratio) throw UsageError("--fix-aspect-ratio applies to the pinhole model only");
    auto bar = [](int done, int total) {
        const int w = 30, fill = total ? done * w / total : w;
        std::cerr << "\rcorners [" << std::string(fill, '#') << std::string(w - fill, ' ') << "] " << done << "/" << total
                  << std::flush;
        if (done == total) std::cerr << "\n";
    };
    IntrinsicsResult r;
    try {
        r = calibrate_intrinsics(images, board, p, bar);
    } catch (const std::invalid_argument& e) {
        throw InputError(std::string(e.what()) + " (" + (a.recording.empty() ? "--images" : "--recording " + a.recording) +
                         ", --board " + a.board + ")");
    }
    const auto& c = r.camera;
    std::cout << std::fixed << std::setprecision(3) << "fx " << c.fx << "  fy " << c.fy << "  cx " << c.cx << "  cy "
              << c.cy << "  (" << c.width << "x" << c.height << ")\n"
              << std::setprecision(5);
    if (r.fisheye)
        std::cout << "fisheye k1 k2 k3 k4: " << r.fisheye->k[0] << " " << r.fisheye->k[1] << " " << r.fisheye->k[2] << " "
                  << r.fisheye->k[3] << "\n";
    else
        std::cout << "distortion k1 k2 p1 p2 k3: " << c.distortion[0] << " " << c.distortion[1] << " " << c.distortion[2]
                  << " " << c.distortion[3] << " " << c.distortion[4] << "\n";
    std::cout << std::setprecision(3) << "reprojection RMSE per image: calibration " << r.calibration_mean_px << " ± "
              << r.calibration_sd_px << " px (" << r.calibration_images << " images, OpenCV RMS " << r.opencv_rms_px
              << ")";
    if (r.evaluation_images > 0)
        std::cout << ", held out " << r.evaluation_mean_px << " ± " << r.evaluation_sd_px << " px (" << r.evaluation_images
                  << " images)";
    else
        std::cout << ", none held out";
    std::cout << "\n";
    nlohmann::json camera_json = {{"model", r.fisheye ? "fisheye" : "pinhole"}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
                                  {"cy", c.cy}, {"width", c.width}, {"height", c.height}};
    if (r.fisheye) camera_json["distortion"] = r.fisheye->k;
    else camera_json["distortion"] = c.distortion;
    nlohmann::json rep = {{"camera", camera_json},
                          {"opencv_rms_px", r.opencv_rms_px},
                          {"calibration", {{"images", r.calibration_images}, {"mean_px", r.calibration_mean_px},
                                           {"sd_px", r.calibration_sd_px}}},
                          {"evaluation", {{"images", r.evaluation_images}, {"mean_px", r.evaluation_mean_px},
                                          {"sd_px", r.evaluation_sd_px}}}};
    std::vector<std::vector<Eigen::Vector2d>> all_corners;
    for (const auto& im : r.images) {
        if (!im.found) std::cout << "rejected " << im.name << ": " << im.rejected_reason << "\n";
        rep["images"].push_back({{"name", im.name}, {"found", im.found}, {"held_out", im.held_out},
                                 {"rmse_px", im.rmse_px}, {"rejected_reason", im.rejected_reason}});
        if (im.found) all_corners.push_back(im.corners);
    }
    const std::string coverage = a.coverage.empty()
                                     ? (std::filesystem::path(a.output).replace_extension("").string() + "_coverage.png")
                                     : a.coverage;
    // Three outputs, all or none: a later write that fails removes the earlier ones.
    std::vector<std::string> written;
    try {
        const std::vector<std::pair<std::string, double>> extras = {
            {"reprojection_rmse_calibration_px", r.calibration_mean_px},
            {"reprojection_rmse_evaluation_px", r.evaluation_mean_px},
            {"square_mm", board.square_mm}};
        if (r.fisheye) save_camera_yaml(a.output, *r.fisheye, extras);
        else save_camera_yaml(a.output, c, extras);
        written.push_back(a.output);
        save_corner_coverage_png(coverage, c.width, c.height, all_corners);
        written.push_back(coverage);
        if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << dump_json(rep, 2) << "\n"; });
    } catch (...) {
        for (const auto& f : written) std::filesystem::remove(f);
        throw;
    }
    std::cout << "wrote " << a.output << " and " << coverage << "\n";
    return kOk;
}

struct ExtrinsicsArgs {
    std::string rgb, ahat, board, output;
    double square_mm = 0.0;
    std::vector<std::string> pairs;
};

int run_extrinsics(const ExtrinsicsArgs& a) {
    const ChessboardSpec board = parse_board(a.board, a.square_mm);
    const PinholeIntrinsics rgb = read_camera_yaml(a.rgb), ahat = read_camera_yaml(a.ahat);
    std::vector<StereoView> views;
    for (const auto& pr : a.pairs) {
        const auto comma = pr.find(',');
        if (comma == std::string::npos) throw UsageError("--pairs '" + pr + "': expected RGB_IMAGE,AHAT_IMAGE");
        const GrayImage im_rgb = read_gray_image(pr.substr(0, comma)), im_ahat = read_gray_image(pr.substr(comma + 1));
        if (im_rgb.width != rgb.width || im_rgb.height != rgb.height || im_ahat.width != ahat.width ||
            im_ahat.height != ahat.height)
            throw InputError(pr + ": image sizes do not match the camera files");
        const auto c_rgb = detect_chessboard(im_rgb, board), c_ahat = detect_chessboard(im_ahat, board);
        if (!c_rgb || !c_ahat) {
            std::cout << "rejected " << pr << ": the board was not found in the " << (!c_rgb ? "RGB" : "AHAT") << " image\n";
            continue;
        }
        views.push_back({*c_rgb, *c_ahat});
    }
    ExtrinsicsResult r;
    try {
        r = calibrate_extrinsics(rgb, ahat, board, views);
    } catch (const std::invalid_argument& e) {
        throw InputError(std::string(e.what()) + " (" + std::to_string(views.size()) + " usable of " +
                         std::to_string(a.pairs.size()) + " --pairs, --board " + a.board + ")");
    }
    const Pose& T = r.T_ahat_rgb;
    std::cout << std::fixed << std::setprecision(3) << views.size() << " pairs; T_ahat_rgb: " << T.translation().norm()
              << " mm (" << T.translation().x() << ", " << T.translation().y() << ", " << T.translation().z() << "), "
              << rotation_angle_deg(T.linear()) << " deg\n"
              << "RGB corners in the AHAT image: " << r.rmse_rgb_in_ahat_px_svd << " px (SVD), "
              << r.rmse_rgb_in_ahat_px << " px after the joint refinement (both images: " << r.rmse_joint_px << " px)\n";
    const nlohmann::json j = {{"T_ahat_rgb", pose_to_json(T)}, {"T_ahat_rgb_svd", pose_to_json(r.T_ahat_rgb_svd)},
                              {"rmse_rgb_in_ahat_px", r.rmse_rgb_in_ahat_px},
                              {"rmse_rgb_in_ahat_px_svd", r.rmse_rgb_in_ahat_px_svd},
                              {"rmse_joint_px", r.rmse_joint_px}, {"views", r.views}};
    write_file_atomically(a.output, [&](std::ostream& os) { os << dump_json(j, 2) << "\n"; });
    return kOk;
}

}  // namespace

void register_calibrate(CLI::App& app) {
    auto* cal = app.add_subcommand("calibrate", "Calibration steps before surgery (docs/calibration.md)");
    cal->require_subcommand(1);

    auto fov = std::make_shared<FovArgs>();
    auto* f = cal->add_subcommand("fov", "Horizontal x vertical field of view of a camera model");
    f->add_option("camera", fov->camera, "camera file: unit-ray table (.npy), .json, .yaml (calibrate intrinsics) or .ecam")
        ->required()->check(CLI::ExistingFile);
    f->add_option("--json", fov->json, "also write the result as JSON");
    f->callback([fov] { run_guarded("calibrate fov", [&] { return run_fov(*fov); }); });

    auto ia = std::make_shared<IntrinsicsArgs>();
    auto* in = cal->add_subcommand("intrinsics", "Checkerboard intrinsics from photographs or AHAT reflectivity frames");
    in->add_option("--images", ia->images, "folders of images and/or image files (PNG, JPEG, ...)");
    in->add_option("--recording", ia->recording, "AHAT recording (.ereg): calibrate on its active-brightness frames")
        ->check(CLI::ExistingFile);
    in->add_option("--every", ia->every, "with --recording: use every n-th frame")->capture_default_str()
        ->check(CLI::Range(1, 100000));
    in->add_option("--board", ia->board, "inner corners COLSxROWS, e.g. 9x6")->required();
    in->add_option("--square-mm", ia->square_mm, "chessboard square size in mm")->required()->check(CLI::PositiveNumber);
    in->add_option("--camera-model", ia->camera_model, "pinhole, or fisheye for wide lenses (AHAT)")->capture_default_str()
        ->check(CLI::IsMember({"pinhole", "fisheye"}));
    in->add_option("--eval-fraction", ia->eval_fraction, "share of board images held out for evaluation (0: none)")
        ->capture_default_str()->check(CLI::Range(0.0, 0.9));
    in->add_flag("--fix-aspect-ratio", ia->fix_aspect_ratio, "force fx = fy");
    in->add_option("--seed", ia->seed, "which images are held out")->capture_default_str();
    in->add_option("--coverage", ia->coverage, "corner-coverage PNG (default: next to -o, *_coverage.png)");
    in->add_option("--json", ia->json, "per-image report as JSON");
    in->add_option("-o,--output", ia->output, "camera file (OpenCV YAML)")->required();
    in->callback([ia] { run_guarded("calibrate intrinsics", [&] { return run_intrinsics(*ia); }); });

    auto ea = std::make_shared<ExtrinsicsArgs>();
    auto* ex = cal->add_subcommand("extrinsics", "RGB-AHAT extrinsics from chessboard views seen by both cameras");
    ex->add_option("--rgb", ea->rgb, "RGB camera (YAML from calibrate intrinsics)")->required()->check(CLI::ExistingFile);
    ex->add_option("--ahat", ea->ahat, "AHAT camera (YAML from calibrate intrinsics)")->required()->check(CLI::ExistingFile);
    ex->add_option("--pairs", ea->pairs, "RGB_IMAGE,AHAT_IMAGE of the same board pose, one per pose")->required();
    ex->add_option("--board", ea->board, "inner corners COLSxROWS, e.g. 9x6")->required();
    ex->add_option("--square-mm", ea->square_mm, "chessboard square size in mm")->required()->check(CLI::PositiveNumber);
    ex->add_option("-o,--output", ea->output, "T_ahat_rgb (JSON)")->required();
    ex->callback([ea] { run_guarded("calibrate extrinsics", [&] { return run_extrinsics(*ea); }); });

    auto dc = std::make_shared<DepthCorrectionArgs>();
    auto* d = cal->add_subcommand("depth-correction",
                                  "Region-specific rigid depth correction from tool-traced ground-truth points");
    d->add_option("--recording", dc->recording, "AHAT recording (.ereg) of the surface the points were traced on")
        ->required()->check(CLI::ExistingFile);
    d->add_option("--tool-points", dc->tool_points, "CSV of x,y,z in mm, camera frame")->required()->check(CLI::ExistingFile);
    d->add_option("--region", dc->region, "X,Y,Z,RADIUS (mm, camera frame): where the correction applies; default everywhere");
    d->add_option("--frames", dc->frames, "frames of the recording that make up the measured surface")
        ->capture_default_str()->check(CLI::Range(1, 100000));
    d->add_option("--max-pair-distance", dc->max_pair_distance_mm,
                  "a tool point farther than this (mm) from the measured surface is not used")
        ->capture_default_str()->check(CLI::Range(0.1, 1000.0));
    d->add_option("-o,--output", dc->output, "correction file (JSON) for serve/replay --correction")->required();
    d->callback([dc] { run_guarded("calibrate depth-correction", [&] { return run_depth_correction(*dc); }); });
}

}  // namespace easyreg::cli
