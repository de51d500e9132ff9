#include "easyreg/depth_correction_io.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/errors.hpp"
#include "easyreg/file_util.hpp"

namespace easyreg {
namespace {

nlohmann::json pose_json(const Pose& T) {  // row-major 4x4
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) m.push_back(T.matrix()(i, j));
    return m;
}

nlohmann::json region_json(const Region& r) {
    if (const auto* s = std::get_if<SphereRegion>(&r))
        return {{"type", "sphere"}, {"center_mm", {s->center_mm.x(), s->center_mm.y(), s->center_mm.z()}},
                {"radius_mm", s->radius_mm}};
    if (const auto* b = std::get_if<BoxRegion>(&r)) {
        return {{"type", "box"}, {"T_camera_box", pose_json(b->T_frame_box)},
                {"half_extent_mm", {b->half_extent_mm.x(), b->half_extent_mm.y(), b->half_extent_mm.z()}}};
    }
    return {{"type", "everywhere"}};
}

Pose pose_from_json(const nlohmann::json& m, const std::string& what) {
    if (!m.is_array() || m.size() != 16) throw std::runtime_error(what + " must be 16 numbers (row-major 4x4)");
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m.at(static_cast<std::size_t>(i)).get<double>();
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
        (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
        throw std::runtime_error(what + " is not a rigid transform");
    Pose T = Pose::Identity();
    T.matrix() = M;
    return T;
}

Vec3 vec3(const nlohmann::json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }

nlohmann::json stats(const PointErrors& e) {
    return {{"n", e.distance_mm.size()}, {"median_mm", e.median_mm()}};
}

}  // namespace

std::vector<Vec3> read_tool_points_csv(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw InputError(path.string() + ": cannot open tool points");
    std::vector<Vec3> pts;
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
        const auto hash = line.find('#');
        if (hash != std::string::npos) line.erase(hash);
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        for (char& c : line)
            if (c == ',' || c == ';' || c == '\t') c = ' ';
        std::istringstream ss(line);
        double x, y, z;
        std::string extra;
        if (!(ss >> x >> y >> z) || (ss >> extra)) {
            if (pts.empty() && line.find_first_of("0123456789") == std::string::npos) continue;  // a header
            throw InputError(path.string() + ":" + std::to_string(n) + ": expected three numbers x,y,z (mm), got '" +
                             line + "'");
        }
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
            throw InputError(path.string() + ":" + std::to_string(n) + ": not a finite point");
        pts.emplace_back(x, y, z);
    }
    if (pts.empty()) throw InputError(path.string() + ": no tool points");
    return pts;
}

void save_depth_correction(const std::filesystem::path& path, const DepthCorrectionFit& fit) {
    const nlohmann::json j = {
        {"format", "easyreg-depth-correction"}, {"version", 1},
        {"T_corrected_measured", pose_json(fit.correction.T_corrected_measured)}, {"region", region_json(fit.correction.region)},
        {"tool_points", fit.tool_points}, {"paired", fit.paired},
        {"before", stats(fit.before)}, {"after", stats(fit.after)}, {"reduction", fit.reduction}};
    write_file_atomically(path, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

DepthCorrection load_depth_correction(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw InputError(path.string() + ": cannot open depth correction");
    try {
        const auto j = nlohmann::json::parse(in);
        if (j.value("format", "") != "easyreg-depth-correction")
            throw std::runtime_error("not an easyreg depth correction (\"format\" missing)");
        if (j.value("version", 1) != 1)
            throw std::runtime_error("version " + std::to_string(j.value("version", 0)) + " is not supported (1)");
        DepthCorrection c;
        c.T_corrected_measured = pose_from_json(j.at("T_corrected_measured"), "T_corrected_measured");
        const auto& r = j.at("region");
        const std::string type = r.at("type").get<std::string>();
        if (type == "sphere") {
            const double radius = r.at("radius_mm").get<double>();
            if (!(radius > 0.0)) throw std::runtime_error("region.radius_mm must be > 0");
            c.region = SphereRegion{vec3(r.at("center_mm")), radius};
        } else if (type == "box") {
            c.region = BoxRegion{pose_from_json(r.at("T_camera_box"), "region.T_camera_box"), vec3(r.at("half_extent_mm"))};
        } else if (type != "everywhere") {
            throw std::runtime_error("region.type '" + type + "' is not sphere, box or everywhere");
        }
        return c;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(path.string() + ": " + e.what());
    }
}

}  // namespace easyreg
