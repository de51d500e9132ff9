#include "easyreg/io/depth_correction_io.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg {
namespace {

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
        {"range_offset_mm", fit.correction.range_offset_mm}, {"incidence_mm", fit.correction.incidence_mm},
        {"T_corrected_measured", pose_to_json(fit.correction.T_corrected_measured)}, {"region", region_to_json(fit.correction.region)},
        {"tool_points", fit.tool_points}, {"paired", fit.paired},
        {"before", stats(fit.before)}, {"after", stats(fit.after)}, {"reduction", fit.reduction}};
    write_file_atomically(path, [&](std::ostream& os) { os << dump_json(j, 2) << "\n"; });
}

DepthCorrection load_depth_correction(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw InputError(path.string() + ": cannot open depth correction");
    const auto bytes = read_file_bytes(path);
    const auto j = parse_json(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
    try {
        if (j.value("format", "") != "easyreg-depth-correction")
            throw std::runtime_error("not an easyreg depth correction (\"format\" missing)");
        if (j.value("version", 1) != 1)
            throw std::runtime_error("version " + std::to_string(j.value("version", 0)) + " is not supported (1)");
        DepthCorrection c;
        c.T_corrected_measured = pose_from_json(j.at("T_corrected_measured"), "T_corrected_measured");
        // Files written before the along-ray term hold the paper's (R, t) alone.
        c.range_offset_mm = j.value("range_offset_mm", 0.0);
        if (!std::isfinite(c.range_offset_mm) || std::abs(c.range_offset_mm) > 100.0)
            throw std::runtime_error("range_offset_mm must be a finite number of mm within +-100");
        c.incidence_mm = j.value("incidence_mm", 0.0);
        if (!std::isfinite(c.incidence_mm) || std::abs(c.incidence_mm) > 100.0)
            throw std::runtime_error("incidence_mm must be a finite number of mm within +-100");
        c.region = region_from_json(j.at("region"), "region");
        return c;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(path.string() + ": " + e.what());
    }
}

}  // namespace easyreg
