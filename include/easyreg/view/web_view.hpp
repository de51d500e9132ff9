#pragma once
// `serve --ui-port 8080` / `replay --ui-port`: one page in a browser showing the session live —
// the overlay image (~10 fps), state and reason, rolling plots of latency, RMSE and fps, the
// event log — and its controls: register, reset, pause/resume, snapshot, the region of interest
// by a click on the anatomy, and for a replay play/pause/step (docs/visual-check.md).
//
// A session-core sink keeps the newest frame and the figures; HTTP threads (cpp-httplib)
// render pictures from the newest frame at their own bounded rate, only while a page asks, so
// the view never slows tracking. Loopback by default; beyond loopback a token is required
// (the headset port's rule), sent as `Authorization: Bearer T` or `?token=T`.
#include <memory>
#include <string>

#include "easyreg/core/types.hpp"
#include "easyreg/session/recording_source.hpp"
#include "easyreg/session/session_core.hpp"
#include "easyreg/view/overlay.hpp"

namespace easyreg::view {

struct WebViewConfig {
    std::string bind = "127.0.0.1";
    int port = 8080;                 ///< 0: any free port (tests)
    std::string token;               ///< required (non-empty) when `bind` is not loopback
    std::string source = "serve";    ///< "serve" or "replay", for the page
    std::string server_name = "easyreg " EASYREG_VERSION_STRING;
    std::string model_name;
    double max_overlay_fps = 10.0;   ///< overlay pictures rendered per second at most
    double max_views_fps = 2.0;      ///< orthographic views likewise
    ResidualColours colours;
};

class WebView {
public:
    /// Validates (a token beyond loopback), binds, and adds its sink to `core` (before run).
    /// `playback` (replay) makes the page's play/pause/step work. Throws std::invalid_argument
    /// or std::runtime_error naming what is wrong.
    WebView(WebViewConfig config, session::SessionCore& core, const PointCloud& model,
            std::shared_ptr<session::PlaybackControl> playback = nullptr);
    ~WebView();
    WebView(const WebView&) = delete;
    WebView& operator=(const WebView&) = delete;

    [[nodiscard]] int port() const;
    void start();
    void stop();  ///< idempotent

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg::view
