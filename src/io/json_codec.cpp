#include "easyreg/io/json_codec.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace easyreg {
namespace {

std::string str(std::string_view s) { return std::string(s); }

}  // namespace

nlohmann::json pose_to_json(const Pose& T) {
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m.push_back(T.matrix()(r, c));
    return m;
}

Pose pose_from_json(const nlohmann::json& j, std::string_view what) {
    if (j.is_object()) {
        check_known_keys(j, str(what), {"translation_mm", "rotation_deg"});
        Pose T = Pose::Identity();
        if (j.contains("translation_mm")) T.translation() = vec3_from_json(j["translation_mm"], str(what) + ".translation_mm");
        if (j.contains("rotation_deg")) {
            const Vec3 r = vec3_from_json(j["rotation_deg"], str(what) + ".rotation_deg");
            if (r.norm() > 0) T.linear() = Eigen::AngleAxisd(r.norm() * M_PI / 180.0, r.normalized()).toRotationMatrix();
        }
        return T;
    }
    if (!j.is_array() || (j.size() != 16 && j.size() != 12))
        throw std::invalid_argument(str(what) + " must be 16 numbers (a 4x4 matrix, row-major)");
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    for (std::size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
            throw std::invalid_argument(str(what) + ": element " + std::to_string(i) + " is not a finite number");
        M(static_cast<int>(i / 4), static_cast<int>(i % 4)) = j[i].get<double>();
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
        (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
        throw std::invalid_argument(str(what) + " is not a rigid transform");
    Pose T = Pose::Identity();
    T.matrix() = M;
    return T;
}

nlohmann::json vec3_to_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

Vec3 vec3_from_json(const nlohmann::json& j, std::string_view what) {
    if (!j.is_array() || j.size() != 3) throw std::invalid_argument(str(what) + " must be 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
        if (!j[static_cast<std::size_t>(i)].is_number()) throw std::invalid_argument(str(what) + " must be 3 numbers");
        v[i] = j[static_cast<std::size_t>(i)].get<double>();
    }
    if (!v.allFinite()) throw std::invalid_argument(str(what) + " is not finite");
    return v;
}

nlohmann::json region_to_json(const Region& region) {
    if (const auto* s = std::get_if<SphereRegion>(&region))
        return {{"shape", "sphere"}, {"center_mm", vec3_to_json(s->center_mm)}, {"radius_mm", s->radius_mm}};
    if (const auto* b = std::get_if<BoxRegion>(&region))
        return {{"shape", "box"}, {"T_frame_box", pose_to_json(b->T_frame_box)},
                {"half_extent_mm", vec3_to_json(b->half_extent_mm)}};
    return {{"shape", "everywhere"}};
}

Region region_from_json(const nlohmann::json& j, std::string_view what) {
    StrictObject o(j, str(what) + ".");
    const std::string shape = o.has("shape") ? o.require_as<std::string>("shape") : o.require_as<std::string>("type");
    Region out;
    if (shape == "sphere") {
        const double radius = o.require_as<double>("radius_mm");
        if (!(radius > 0.0) || !std::isfinite(radius)) throw std::invalid_argument(o.name("radius_mm") + " must be > 0");
        out = SphereRegion{vec3_from_json(o.require("center_mm"), o.name("center_mm")), radius};
    } else if (shape == "box") {
        const char* key = o.has("T_frame_box") ? "T_frame_box" : "T_camera_box";
        const Vec3 half = vec3_from_json(o.require("half_extent_mm"), o.name("half_extent_mm"));
        if (!(half.array() > 0.0).all()) throw std::invalid_argument(o.name("half_extent_mm") + " must be > 0");
        out = BoxRegion{pose_from_json(o.require(key), o.name(key)), half};
    } else if (shape != "everywhere" && shape != "none") {
        throw std::invalid_argument(o.name("shape") + " '" + shape + "' is not sphere, box or everywhere");
    }
    o.finish();
    return out;
}

StrictObject::StrictObject(const nlohmann::json& j, std::string where) : json_(j), where_(std::move(where)) {
    if (!j.is_object()) {
        std::string name = where_;
        if (!name.empty() && name.back() == '.') name.pop_back();
        throw std::invalid_argument((name.empty() ? std::string("the document") : "'" + name + "'") + " must be a JSON object");
    }
}

bool StrictObject::has(std::string_view key) {
    known_.push_back(str(key));
    return json_.contains(str(key));
}

const nlohmann::json& StrictObject::require(std::string_view key) {
    if (!has(key)) throw std::invalid_argument("missing key '" + name(key) + "'");
    return json_.at(str(key));
}

void StrictObject::allow(std::initializer_list<std::string_view> keys) {
    for (auto k : keys) known_.push_back(str(k));
}

void StrictObject::finish() const {
    for (const auto& [key, value] : json_.items())
        if (std::find(known_.begin(), known_.end(), key) == known_.end())
            throw std::invalid_argument("unknown key '" + where_ + key + "'");
}

void check_known_keys(const nlohmann::json& j, const std::string& where, const std::vector<std::string>& known) {
    if (!j.is_object()) throw std::invalid_argument(where + ": expected a JSON object");
    for (const auto& [key, value] : j.items())
        if (std::find(known.begin(), known.end(), key) == known.end()) {
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            throw std::invalid_argument(where + ": unknown key '" + key + "' (known: " + list + ")");
        }
}

}  // namespace easyreg
