#include "pipeline_config.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/errors.hpp"

namespace easyreg::cli {
namespace {

using nlohmann::json;

IcpMethod method_named(const std::string& name) {
    for (IcpMethod m : all_icp_methods())
        if (method_name(m) == name) return m;
    throw std::invalid_argument("unknown tracking_method '" + name + "'");
}

template <typename T>
void take(const json& j, const char* key, T& into) {
    if (j.contains(key)) into = j.at(key).get<T>();
}

void check_keys(const json& j, std::initializer_list<const char*> known, const std::string& where) {
    for (const auto& [key, value] : j.items()) {
        bool ok = false;
        for (const char* k : known) ok = ok || key == k;
        if (!ok) throw std::invalid_argument("unknown key '" + where + key + "'");
    }
}

}  // namespace

void apply_config_file(const std::string& path, SessionConfig& c) {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": cannot read");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
        const json j = json::parse(ss.str());
        if (!j.is_object()) throw std::invalid_argument("the file must hold one JSON object");
        check_keys(j, {"pipeline", "gate", "server"}, "");
        if (j.contains("pipeline")) {
            const json& p = j["pipeline"];
            check_keys(p, {"registration_pixel_stride", "tracking_pixel_stride", "box_margin_mm", "tracking_method",
                           "lost_after_failures", "max_registration_rmse_mm", "velocity_smoothing",
                           "correction_fit_rotation", "correction_region_margin_mm"}, "pipeline.");
            take(p, "correction_region_margin_mm", c.pipeline.correction_region_margin_mm);
            take(p, "correction_fit_rotation", c.pipeline.correction.fit_rotation);
            take(p, "registration_pixel_stride", c.pipeline.registration_pixel_stride);
            take(p, "tracking_pixel_stride", c.pipeline.tracking_pixel_stride);
            take(p, "box_margin_mm", c.pipeline.box_margin_mm);
            if (p.contains("tracking_method")) c.pipeline.tracking_method = method_named(p["tracking_method"].get<std::string>());
            take(p, "lost_after_failures", c.pipeline.lost_after_failures);
            take(p, "max_registration_rmse_mm", c.pipeline.max_registration_rmse_mm);
            take(p, "velocity_smoothing", c.pipeline.velocity_smoothing);
        }
        if (j.contains("gate")) {
            const json& g = j["gate"];
            auto& q = c.pipeline.gate;
            check_keys(g, {"min_scene_points", "max_rmse_mm", "min_inlier_fraction", "min_support_ratio",
                           "reject_ill_conditioned", "max_speed_mm_s", "max_rotation_rate_deg_s", "jump_slack_mm",
                           "jump_slack_deg"}, "gate.");
            take(g, "min_scene_points", q.min_scene_points);
            take(g, "max_rmse_mm", q.max_rmse_mm);
            take(g, "min_inlier_fraction", q.min_inlier_fraction);
            take(g, "min_support_ratio", q.min_support_ratio);
            take(g, "reject_ill_conditioned", q.reject_ill_conditioned);
            take(g, "max_speed_mm_s", q.max_speed_mm_s);
            take(g, "max_rotation_rate_deg_s", q.max_rotation_rate_deg_s);
            take(g, "jump_slack_mm", q.jump_slack_mm);
            take(g, "jump_slack_deg", q.jump_slack_deg);
        }
        if (j.contains("server")) {
            const json& s = j["server"];
            check_keys(s, {"hello_timeout_s", "idle_timeout_s", "stall_timeout_s", "send_timeout_s", "queue_frames",
                           "status_interval_s"}, "server.");
            take(s, "hello_timeout_s", c.server.hello_timeout_s);
            take(s, "idle_timeout_s", c.server.idle_timeout_s);
            take(s, "stall_timeout_s", c.server.stall_timeout_s);
            take(s, "send_timeout_s", c.server.send_timeout_s);
            take(s, "queue_frames", c.server.queue_frames);
            take(s, "status_interval_s", c.server.status_interval_s);
        }
        if (c.pipeline.tracking_pixel_stride < 1 || c.pipeline.registration_pixel_stride < 1)
            throw std::invalid_argument("pixel strides must be at least 1");
        if (c.server.queue_frames < 1) throw std::invalid_argument("server.queue_frames must be at least 1");
    } catch (const json::exception& e) {
        throw InputError(path + ": " + e.what());
    } catch (const std::invalid_argument& e) {
        throw InputError(path + ": " + e.what());
    }
}

}  // namespace easyreg::cli
