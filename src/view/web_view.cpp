#include "easyreg/view/web_view.hpp"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include "easyreg/io/json_text.hpp"
#include <thread>

#include "easyreg/core/stats.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/view/frame_pictures.hpp"
#include "web_assets.hpp"
#include "web_state.hpp"

namespace easyreg::view {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

/// A picture rendered from the newest frame at most `max_fps` times a second, and only when a
/// page asks: with no browser open the view costs nothing.
class PictureCache {
public:
    explicit PictureCache(double max_fps) : min_interval_(1.0 / std::max(0.1, max_fps)) {}
    template <typename Render>
    std::shared_ptr<const std::vector<std::uint8_t>> get(const session::SessionFrame& f, Render&& render) {
        std::lock_guard lock(mutex_);
        const bool fresh = bytes_ && sequence_ == f.frame->sequence;
        const bool too_soon = bytes_ && std::chrono::duration<double>(Clock::now() - rendered_at_).count() < min_interval_;
        if (!fresh && !too_soon) {
            const auto t0 = Clock::now();
            bytes_ = std::make_shared<const std::vector<std::uint8_t>>(render(f));
            render_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
            rendered_at_ = Clock::now();
            sequence_ = f.frame->sequence;
        }
        return bytes_;
    }
    double render_ms() const {
        std::lock_guard lock(mutex_);
        return render_ms_;
    }

private:
    mutable std::mutex mutex_;
    double min_interval_;
    std::shared_ptr<const std::vector<std::uint8_t>> bytes_;
    std::uint64_t sequence_ = 0;
    Clock::time_point rendered_at_;
    double render_ms_ = 0;
};

void send_json(httplib::Response& res, const json& j, int status = 200) {
    res.status = status;
    res.set_header("Cache-Control", "no-store");
    res.set_content(dump_json(j), "application/json");
}

std::optional<session::Command> command_named(const std::string& name) {
    for (auto c : {session::Command::register_now, session::Command::reset, session::Command::pause, session::Command::resume,
                   session::Command::snapshot})
        if (name == session::command_name(c)) return c;
    return std::nullopt;
}

}  // namespace

struct WebView::Impl {
    WebViewConfig config;
    session::SessionCore& core;
    const PointCloud& model;
    Vec3 model_centre;
    std::shared_ptr<session::PlaybackControl> playback;
    std::shared_ptr<detail::WebState> state = std::make_shared<detail::WebState>();
    httplib::Server http;
    int bound_port = -1;
    std::thread thread;
    std::atomic<bool> started{false};
    PictureCache overlay, views;

    Impl(WebViewConfig c, session::SessionCore& k, const PointCloud& m, std::shared_ptr<session::PlaybackControl> p)
        : config(std::move(c)),
          core(k),
          model(m),
          model_centre(bounding_box(m.points).center()),
          playback(std::move(p)),
          overlay(config.max_overlay_fps),
          views(config.max_views_fps) {}

    bool authorised(const httplib::Request& req) const {
        if (config.token.empty()) return true;
        std::string given = req.has_param("token") ? req.get_param_value("token") : "";
        const std::string auth = req.get_header_value("Authorization");
        if (auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
        return net::detail::constant_time_equal(given, config.token);
    }

    std::vector<std::uint8_t> render_jpeg(const session::SessionFrame& f, bool is_overlay) const {
        const FrameDrawing d = frame_drawing(f, model, config.colours);
        return encode_jpeg(is_overlay ? render_overlay(d.view, d.points, d.style)
                                      : render_orthographic_views(d.view, d.points, d.style, f.frame->height / 2));
    }

    void picture(httplib::Response& res, PictureCache& cache, bool is_overlay) {
        const auto f = state->newest();
        if (!f) {
            res.status = 503;
            res.set_content("no frame yet", "text/plain");
            return;
        }
        const auto bytes = cache.get(*f, [&](const session::SessionFrame& g) { return render_jpeg(g, is_overlay); });
        res.set_header("Cache-Control", "no-store");
        res.set_header("X-Frame-Sequence", std::to_string(f->frame->sequence));
        res.set_content(reinterpret_cast<const char*>(bytes->data()), bytes->size(), "image/jpeg");
    }

    json state_json(std::uint64_t since) {
        json j = state->state_json(since);
        const auto f = state->newest();
        j["model_pixel"] = nullptr;
        if (f && f->result && f->result->pose_valid)
            if (auto px = project_model_point(*f->camera, f->result->T_camera_model, model_centre))
                j["model_pixel"] = {px->x(), px->y()};
        j["region"] = nullptr;
        if (f)
            if (const auto* s = std::get_if<SphereRegion>(&f->region))
                j["region"] = {{"frame", f->region_frame == RegionFrame::world ? "world" : "camera"}, {"shape", "sphere"},
                               {"center_mm", {s->center_mm.x(), s->center_mm.y(), s->center_mm.z()}}, {"radius_mm", s->radius_mm}};
        j["playback"] = playback ? json{{"playing", playback->playing()}} : json(nullptr);
        j["render_ms"] = overlay.render_ms();
        return j;
    }

    /// A click on the image: a sphere around the surface point under it, in the world frame
    /// when the frame has the head's pose (so the region stays on the anatomy as the head moves).
    void set_roi(const json& body, httplib::Response& res) {
        if (body.value("clear", false)) {
            core.submit(net::RoiMessage{std::monostate{}, RegionFrame::camera});
            return send_json(res, {{"ok", true}, {"cleared", true}});
        }
        const auto f = state->newest();
        if (!f) return send_json(res, {{"error", "no frame yet"}}, 409);
        const double radius = body.value("radius_mm", 60.0);
        if (!body.contains("u") || !body.contains("v") || !body["u"].is_number() || !body["v"].is_number() || !(radius > 0) ||
            radius > 1000)
            return send_json(res, {{"error", "give u, v (pixels) and radius_mm (0 to 1000)"}}, 400);
        const int u = static_cast<int>(std::lround(body["u"].get<double>())), v = static_cast<int>(std::lround(body["v"].get<double>()));
        if (u < 0 || v < 0 || u >= f->frame->width || v >= f->frame->height)
            return send_json(res, {{"error", "pixel outside the image"}}, 400);
        const auto range = median_valid_range(*f->frame, u, v);
        const auto ray = f->camera->ray(u, v);
        if (!range || !ray) return send_json(res, {{"error", "no depth at that pixel"}}, 409);
        Vec3 p = *ray * *range;
        if (f->correction && region_contains(f->correction->region, p)) p = f->correction->apply(p);
        net::RoiMessage roi;
        roi.frame = f->frame->T_world_rig ? RegionFrame::world : RegionFrame::camera;
        if (f->frame->T_world_rig) p = *f->frame->T_world_rig * f->T_rig_camera * p;
        roi.region = SphereRegion{p, radius};
        core.submit(roi);
        send_json(res, {{"ok", true}, {"frame", roi.frame == RegionFrame::world ? "world" : "camera"},
                        {"center_mm", {p.x(), p.y(), p.z()}}, {"radius_mm", radius}});
    }

    static std::optional<json> body_json(const httplib::Request& req, httplib::Response& res) {
        auto j = parse_json_or_discarded(req.body);
        if (j.is_discarded() || !j.is_object()) {
            send_json(res, {{"error", "the body is not a JSON object"}}, 400);
            return std::nullopt;
        }
        return j;
    }

    void routes() {
        http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
            if (authorised(req)) return httplib::Server::HandlerResponse::Unhandled;
            res.status = 401;
            res.set_content("wrong or missing token (Authorization: Bearer TOKEN, or ?token=TOKEN)", "text/plain");
            return httplib::Server::HandlerResponse::Handled;
        });
        for (const auto& asset : detail::web_assets())
            http.Get(asset.path, [asset](const httplib::Request&, httplib::Response& res) {
                res.set_header("Cache-Control", "no-store");
                res.set_content(asset.content, asset.mime);
            });
        http.Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
            const auto f = state->newest();
            send_json(res, {{"server", config.server_name}, {"model", config.model_name}, {"source", config.source},
                            {"playback", playback != nullptr},
                            {"image", {{"width", f ? f->frame->width : 512}, {"height", f ? f->frame->height : 512}}}});
        });
        http.Get("/api/state", [this](const httplib::Request& req, httplib::Response& res) {
            std::uint64_t since = 0;
            if (req.has_param("since")) since = std::strtoull(req.get_param_value("since").c_str(), nullptr, 10);
            send_json(res, state_json(since));
        });
        http.Get("/api/overlay.jpg", [this](const httplib::Request&, httplib::Response& res) { picture(res, overlay, true); });
        http.Get("/api/views.jpg", [this](const httplib::Request&, httplib::Response& res) { picture(res, views, false); });
        http.Post("/api/command", [this](const httplib::Request& req, httplib::Response& res) {
            const auto body = body_json(req, res);
            if (!body) return;
            const auto c = command_named(body->value("command", ""));
            if (!c) return send_json(res, {{"error", "command is one of register, reset, pause, resume, snapshot"}}, 400);
            core.submit(net::CommandMessage{*c});
            send_json(res, {{"ok", true}});
        });
        http.Post("/api/roi", [this](const httplib::Request& req, httplib::Response& res) {
            if (const auto body = body_json(req, res)) set_roi(*body, res);
        });
        http.Post("/api/playback", [this](const httplib::Request& req, httplib::Response& res) {
            if (!playback) return send_json(res, {{"error", "only a replay has playback controls"}}, 404);
            const auto body = body_json(req, res);
            if (!body) return;
            const std::string action = body->value("action", "");
            if (action == "play") playback->play();
            else if (action == "pause") playback->pause();
            else if (action == "step") playback->step();
            else return send_json(res, {{"error", "action is play, pause or step"}}, 400);
            send_json(res, {{"ok", true}});
        });
    }
};

WebView::WebView(WebViewConfig config, session::SessionCore& core, const PointCloud& model,
                 std::shared_ptr<session::PlaybackControl> playback)
    : impl_(std::make_unique<Impl>(std::move(config), core, model, std::move(playback))) {
    auto& c = impl_->config;
    if (!net::detail::is_loopback(c.bind) && c.token.empty())
        throw std::invalid_argument("--ui-bind " + c.bind + " listens beyond loopback: a --token is required");
    if (c.port < 0 || c.port > 65535) throw std::invalid_argument("--ui-port " + std::to_string(c.port) + " is out of range");
    impl_->routes();
    impl_->bound_port = c.port == 0 ? impl_->http.bind_to_any_port(c.bind) : (impl_->http.bind_to_port(c.bind, c.port) ? c.port : -1);
    if (impl_->bound_port < 0)
        throw std::runtime_error("the web view cannot listen on " + c.bind + ":" + std::to_string(c.port) + " (in use?)");
    // Deep enough that a browser on a slow machine never holds up the core; a full queue drops
    // frames for the view only.
    core.add_sink(impl_->state, {"web view", 4});
}

WebView::~WebView() { stop(); }

int WebView::port() const { return impl_->bound_port; }

void WebView::start() {
    if (impl_->started.exchange(true)) return;
    impl_->thread = std::thread([this] { impl_->http.listen_after_bind(); });
}

void WebView::stop() {
    impl_->http.stop();
    if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace easyreg::view
