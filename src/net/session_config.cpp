#include "easyreg/net/session_config.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/json_codec.hpp"

namespace easyreg::net {
namespace {

using nlohmann::json;

void read_pipeline(StrictObject p, PipelineParams& c) {
    // Ranges: what each value can sensibly be; beyond them a setting switches a safeguard off
    // (a gate that passes anything) or makes the pipeline useless, and is refused by name.
    p.optional("correction_region_margin_mm", c.correction_region_margin_mm, 0.0, 200.0);
    p.optional("correction_fit_rotation", c.correction.fit_rotation);
    p.optional("correction_fit_incidence", c.correction.fit_incidence);
    p.optional("correction_surface_map", c.correction_surface_map);
    p.optional("correction_surface_map_from_frame", c.correction_surface_map_from_frame);
    p.optional("correction_max_offset_mm", c.correction_limits.max_offset_mm, 1.0, 30.0);
    p.optional("correction_max_incidence_mm", c.correction_limits.max_incidence_mm, 1.0, 30.0);
    p.optional("correction_max_residual_mm", c.correction_limits.max_residual_mm, 0.5, 10.0);
    p.optional("require_confirmed_registration", c.require_confirmed_registration);
    p.optional("registration_memory_s", c.registration_memory_s, 0.0, 10.0);
    p.optional("registration_pixel_stride", c.registration_pixel_stride, 1, 8);
    p.optional("tracking_pixel_stride", c.tracking_pixel_stride, 1, 8);
    p.optional("fine_tracking_window_px", c.fine_tracking_window_px, 0, 1000000);
    p.optional("box_margin_mm", c.box_margin_mm, 0.0, 100.0);
    if (p.has("tracking_method")) {
        const auto name = p.require_as<std::string>("tracking_method");
        const auto m = icp_method_named(name);
        if (!m) throw std::invalid_argument("unknown tracking_method '" + name + "'");
        c.tracking_method = *m;
    }
    p.optional("lost_after_failures", c.lost_after_failures, 1, 100);
    p.optional("max_registration_rmse_mm", c.max_registration_rmse_mm, 0.1, 5.0);
    p.optional("velocity_smoothing", c.velocity_smoothing, 0.01, 1.0);
    p.optional("predict_after_s", c.predict_after_s, 0.0, 10.0);
    p.finish();
}

void read_gate(StrictObject g, QualityGateParams& q) {
    // The gate is what keeps a wrong pose off the patient: each limit may be tuned, not
    // opened so wide that it passes anything.
    g.optional("min_scene_points", q.min_scene_points, 30, 100000);
    g.optional("max_rmse_mm", q.max_rmse_mm, 0.1, 10.0);
    g.optional("min_inlier_fraction", q.min_inlier_fraction, 0.05, 1.0);
    g.optional("min_silhouette_fraction", q.min_silhouette_fraction, 0.3, 1.0);
    g.optional("min_support_ratio", q.min_support_ratio, 0.05, 1.0);
    g.optional("reject_ill_conditioned", q.reject_ill_conditioned);
    g.optional("max_speed_mm_s", q.max_speed_mm_s, 1.0, 2000.0);
    g.optional("max_rotation_rate_deg_s", q.max_rotation_rate_deg_s, 1.0, 1000.0);
    g.optional("jump_slack_mm", q.jump_slack_mm, 0.0, 50.0);
    g.optional("jump_slack_deg", q.jump_slack_deg, 0.0, 30.0);
    g.finish();
}

void read_server(StrictObject s, ServerConfig& c) {
    s.optional("hello_timeout_s", c.hello_timeout_s);
    s.optional("idle_timeout_s", c.idle_timeout_s);
    s.optional("stall_timeout_s", c.stall_timeout_s);
    s.optional("send_timeout_s", c.send_timeout_s);
    s.optional("queue_frames", c.queue_frames);
    s.optional("max_viewers", c.max_viewers);
    s.optional("max_pending", c.max_pending);
    s.optional("status_interval_s", c.status_interval_s);
    s.finish();
}

}  // namespace

void apply_config_file(const std::string& path, SessionConfig& c) {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": cannot read");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
        const json j = parse_json(ss.str(), path);
        StrictObject top(j, "");
        if (top.has("pipeline")) read_pipeline(StrictObject(top.require("pipeline"), "pipeline."), c.pipeline);
        if (top.has("gate")) read_gate(StrictObject(top.require("gate"), "gate."), c.pipeline.gate);
        if (top.has("server")) read_server(StrictObject(top.require("server"), "server."), c.server);
        top.finish();
        if (auto problem = server_config_problem(c.server)) throw std::invalid_argument(*problem);
    } catch (const json::exception& e) {
        throw InputError(path + ": " + e.what());
    } catch (const std::invalid_argument& e) {
        throw InputError(path + ": " + e.what());
    }
}

}  // namespace easyreg::net
