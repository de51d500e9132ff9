// Scenario JSON -> Scenario. Unknown keys are refused so a typo never silently does nothing.
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/sim/scenario.hpp"

namespace easyreg::sim {
namespace {

using nlohmann::json;

void only_keys(const json& j, const std::string& where, const std::vector<std::string>& allowed) {
    check_known_keys(j, where, allowed);
}

Vec3 vec3(const json& j, const std::string& where) { return vec3_from_json(j, where); }

/// Overwrites `out` when `key` is there; a value of the wrong kind or range is refused.
template <typename T>
void read(const json& j, const char* key, T& out, const std::string& where) {
    if (j.contains(key)) out = json_value_as<T>(j.at(key), where + "." + key);
}

void read_vec(const json& j, const char* key, Vec3& out, const std::string& where) {
    if (j.contains(key)) out = vec3(j.at(key), where + "." + key);
}

std::vector<Waypoint> parse_path(const json& j, const std::string& where) {
    if (!j.is_array()) throw std::invalid_argument(where + ": expected an array of waypoints");
    std::vector<Waypoint> path;
    for (std::size_t i = 0; i < j.size(); ++i) {
        const std::string w = where + "[" + std::to_string(i) + "]";
        only_keys(j[i], w, {"t_s", "speed_mm_s", "angular_speed_deg_s", "offset_mm", "rotation_deg"});
        Waypoint p;
        read_vec(j[i], "offset_mm", p.offset_mm, w);
        read_vec(j[i], "rotation_deg", p.rotation_deg, w);
        if (j[i].contains("t_s")) {
            read(j[i], "t_s", p.t_s, w);
        } else if (i == 0) {
            p.t_s = 0.0;
        } else if (j[i].contains("speed_mm_s") || j[i].contains("angular_speed_deg_s")) {
            // Time from the segment length and the speed given for it.
            double v = 0, w_deg = 0;
            read(j[i], "speed_mm_s", v, w);
            read(j[i], "angular_speed_deg_s", w_deg, w);
            const auto& prev = path.back();
            const double dt_lin = v > 0 ? (p.offset_mm - prev.offset_mm).norm() / v : 0.0;
            const double dt_rot = w_deg > 0 ? (p.rotation_deg - prev.rotation_deg).norm() / w_deg : 0.0;
            if (v <= 0 && w_deg <= 0) throw std::invalid_argument(w + ": speed must be positive");
            p.t_s = prev.t_s + std::max(dt_lin, dt_rot);
        } else {
            throw std::invalid_argument(w + ": needs t_s, speed_mm_s or angular_speed_deg_s");
        }
        if (!path.empty() && p.t_s < path.back().t_s)
            throw std::invalid_argument(w + ": waypoint times must not decrease");
        path.push_back(p);
    }
    return path;
}

Motion parse_motion(const json& j, const std::string& where) {
    only_keys(j, where, {"path", "linear_mm_s", "angular_deg_s", "sway_mm", "sway_hz", "jitter_deg"});
    Motion m;
    if (j.contains("path")) m.path = parse_path(j.at("path"), where + ".path");
    read_vec(j, "linear_mm_s", m.linear_mm_s, where);
    read_vec(j, "angular_deg_s", m.angular_deg_s, where);
    read_vec(j, "sway_mm", m.sway_amplitude_mm, where);
    read_vec(j, "jitter_deg", m.rotation_jitter_deg, where);
    read(j, "sway_hz", m.sway_hz, where);
    return m;
}

Pose parse_pose(const json& j, const std::string& where) { return pose_from_json(j, where); }

/// Every sensor key of the scenario JSON beside "preset", and the field it sets.
struct SensorFields {
    std::vector<std::pair<const char*, bool*>> flags;
    std::vector<std::pair<const char*, double*>> numbers;
};
SensorFields sensor_fields(SensorModelParams& s) {
    return {{{"depth_noise", &s.depth_noise}, {"material_bias", &s.material_bias},
             {"low_signal", &s.low_signal}, {"phase_wrap", &s.phase_wrap},
             {"flying_pixels", &s.flying_pixels}, {"brightness_noise", &s.brightness_noise},
             {"incidence_bias", &s.incidence_bias}, {"bias_variation", &s.bias_variation},
             {"multipath", &s.multipath}, {"motion_blur", &s.motion_blur},
             {"correlated_noise", &s.correlated_noise}},
            {{"brightness_gain", &s.brightness_gain}, {"illumination_exponent", &s.illumination_exponent},
             {"ab_saturation", &s.ab_saturation}, {"sigma_ref_mm", &s.sigma_ref_mm},
             {"ab_ref", &s.ab_ref}, {"sigma_min_mm", &s.sigma_min_mm},
             {"low_signal_ab", &s.low_signal_ab}, {"wrap_range_mm", &s.wrap_range_mm},
             {"flying_edge_mm", &s.flying_edge_mm}, {"flying_probability", &s.flying_probability},
             {"incidence_share", &s.incidence_share}, {"incidence_cos_min", &s.incidence_cos_min},
             {"bias_variation_share", &s.bias_variation_share},
             {"bias_variation_wavelength_mm", &s.bias_variation_wavelength_mm},
             {"multipath_gain", &s.multipath_gain}, {"multipath_decay_mm", &s.multipath_decay_mm},
             {"exposure_ms", &s.exposure_ms}, {"noise_fixed_share", &s.noise_fixed_share},
             {"noise_slow_share", &s.noise_slow_share}, {"noise_slow_period_s", &s.noise_slow_period_s}}};
}

void parse_sensor(const json& j, SensorModelParams& s) {
    const std::string w = "sensor";
    // The preset first, so that the keys beside it adjust it.
    if (j.contains("preset")) {
        std::string name;
        read(j, "preset", name, w);
        try {
            s = sensor_preset(name);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("sensor.preset: " + std::string(e.what()));
        }
    }
    const SensorFields fields = sensor_fields(s);
    std::vector<std::string> keys{"preset"};
    for (const auto& f : fields.flags) keys.emplace_back(f.first);
    for (const auto& f : fields.numbers) keys.emplace_back(f.first);
    only_keys(j, w, keys);
    for (const auto& [key, flag] : fields.flags) read(j, key, *flag, w);
    for (const auto& [key, value] : fields.numbers) read(j, key, *value, w);
    validate_sensor(s);
}

}  // namespace

std::string sensor_model_json(const SensorModelParams& params) {
    SensorModelParams copy = params;
    json j = json::object();
    const SensorFields fields = sensor_fields(copy);
    for (const auto& [key, flag] : fields.flags) j[key] = *flag;
    for (const auto& [key, value] : fields.numbers) j[key] = *value;
    return dump_json(j);
}

Scenario parse_scenario_json(const std::string& text, const TriangleMesh& mesh) {
    json j;
    try {
        j = parse_json(text, "scenario");
    } catch (const InputError& e) {
        throw std::invalid_argument(e.what());
    }
    only_keys(j, "scenario", {"fps", "frames", "seed", "start_ticks", "anatomy", "view", "head",
                              "table", "occluders", "boards", "sensor", "comment"});
    TableSpec table;
    if (j.contains("table")) {
        const auto& t = j.at("table");
        only_keys(t, "table", {"enabled", "height_mm", "size_mm", "material"});
        read(t, "enabled", table.enabled, "table");
        read(t, "height_mm", table.height_mm, "table");
        read(t, "material", table.material, "table");
        if (t.contains("size_mm")) {
            const auto sz = t.at("size_mm").get<std::vector<double>>();
            if (sz.size() != 2) throw std::invalid_argument("table.size_mm: expected [x, y]");
            table.size_x_mm = sz[0];
            table.size_y_mm = sz[1];
        }
        (void)material_by_name(table.material);
    }
    Placement pl;
    std::string anatomy_material = "skin";
    Motion anatomy_motion;
    if (j.contains("anatomy")) {
        const auto& a = j.at("anatomy");
        only_keys(a, "anatomy", {"material", "rotation_deg", "on_table", "position_mm", "motion"});
        read(a, "material", anatomy_material, "anatomy");
        (void)material_by_name(anatomy_material);
        read_vec(a, "rotation_deg", pl.rotation_deg, "anatomy");
        read(a, "on_table", pl.on_table, "anatomy");
        read_vec(a, "position_mm", pl.position_mm, "anatomy");
        if (a.contains("motion")) anatomy_motion = parse_motion(a.at("motion"), "anatomy.motion");
    }
    if (j.contains("view")) {
        const auto& v = j.at("view");
        only_keys(v, "view", {"distance_mm", "elevation_deg", "azimuth_deg"});
        read(v, "distance_mm", pl.view_distance_mm, "view");
        read(v, "elevation_deg", pl.view_elevation_deg, "view");
        read(v, "azimuth_deg", pl.view_azimuth_deg, "view");
        if (pl.view_distance_mm <= 0) throw std::invalid_argument("view.distance_mm must be positive");
    }
    pl.table_height_mm = table.height_mm;
    Scenario s = make_scenario(mesh, pl);
    s.table = table;
    s.anatomy_material = anatomy_material;
    s.anatomy_motion = anatomy_motion;

    read(j, "fps", s.fps, "scenario");
    read(j, "frames", s.frames, "scenario");
    read(j, "seed", s.seed, "scenario");
    read(j, "start_ticks", s.start_ticks, "scenario");
    if (!(s.fps > 0.0 && s.fps <= 90.0)) throw std::invalid_argument("fps must be in (0, 90] (AHAT: 45, or 5)");
    if (s.frames < 1) throw std::invalid_argument("frames must be at least 1");

    if (j.contains("head")) {
        const auto& h = j.at("head");
        only_keys(h, "head", {"motion", "T_rig_camera"});
        if (h.contains("motion")) s.head_motion = parse_motion(h.at("motion"), "head.motion");
        if (h.contains("T_rig_camera")) {
            s.T_rig_camera = parse_pose(h.at("T_rig_camera"), "head.T_rig_camera");
            // Keep the camera where the view puts it: the rig sits behind the camera.
            s.T_world_rig_base = s.T_world_rig_base * s.T_rig_camera.inverse();
        }
    }
    if (j.contains("occluders")) {
        const auto& list = j.at("occluders");
        if (!list.is_array()) throw std::invalid_argument("occluders: expected an array");
        for (std::size_t i = 0; i < list.size(); ++i) {
            const std::string w = "occluders[" + std::to_string(i) + "]";
            only_keys(list[i], w, {"center_mm", "radii_mm", "material", "velocity_mm_s", "appear_s", "disappear_s"});
            Occluder o;
            read_vec(list[i], "center_mm", o.center_mm, w);
            read_vec(list[i], "radii_mm", o.radii_mm, w);
            read(list[i], "material", o.material, w);
            read_vec(list[i], "velocity_mm_s", o.velocity_mm_s, w);
            read(list[i], "appear_s", o.appear_s, w);
            read(list[i], "disappear_s", o.disappear_s, w);
            (void)material_by_name(o.material);
            if ((o.radii_mm.array() <= 0).any()) throw std::invalid_argument(w + ".radii_mm must be positive");
            s.occluders.push_back(o);
        }
    }
    if (j.contains("boards")) {
        const auto& list = j.at("boards");
        if (!list.is_array()) throw std::invalid_argument("boards: expected an array");
        for (std::size_t i = 0; i < list.size(); ++i) {
            const std::string w = "boards[" + std::to_string(i) + "]";
            only_keys(list[i], w, {"center_mm", "rotation_deg", "squares", "square_mm", "albedo", "depth_bias_mm"});
            Board b;
            Vec3 centre = Vec3::Zero(), rot = Vec3::Zero();
            read_vec(list[i], "center_mm", centre, w);
            read_vec(list[i], "rotation_deg", rot, w);
            b.T_world_board.translation() = centre;
            if (rot.norm() > 0) b.T_world_board.linear() = Eigen::AngleAxisd(rot.norm() * M_PI / 180.0, rot.normalized()).toRotationMatrix();
            if (list[i].contains("squares")) {
                const auto sq = list[i].at("squares").get<std::vector<int>>();
                if (sq.size() != 2 || sq[0] < 3 || sq[1] < 3) throw std::invalid_argument(w + ".squares: expected [x, y], each at least 3");
                b.squares_x = sq[0];
                b.squares_y = sq[1];
            }
            read(list[i], "square_mm", b.square_mm, w);
            if (!(b.square_mm > 0)) throw std::invalid_argument(w + ".square_mm must be positive");
            if (list[i].contains("albedo")) {
                const auto al = list[i].at("albedo").get<std::vector<double>>();
                if (al.size() != 2) throw std::invalid_argument(w + ".albedo: expected [light, dark]");
                b.albedo_light = al[0];
                b.albedo_dark = al[1];
            }
            read(list[i], "depth_bias_mm", b.depth_bias_mm, w);
            s.boards.push_back(b);
        }
    }
    if (j.contains("sensor")) parse_sensor(j.at("sensor"), s.sensor);
    return s;
}

}  // namespace easyreg::sim
