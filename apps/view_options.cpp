#include "view_options.hpp"

#include <spdlog/spdlog.h>

#include "cli_common.hpp"

namespace easyreg::cli {

void add_view_options(CLI::App& cmd, ViewArgs& a) {
    cmd.add_option("--snapshots", a.snapshots, "write a PNG of what the server sees at every registration, state change and "
                                               "snapshot command into this directory (docs/visual-check.md)");
    cmd.add_option("--ui-port", a.ui_port, "serve the live web view of the session on this port, e.g. 8080 "
                                          "(docs/visual-check.md)")->check(CLI::Range(0, 65535));
    cmd.add_option("--ui-bind", a.ui_bind, "address the web view listens on; beyond loopback the --token is required")
        ->capture_default_str();
}

Views attach_views(session::SessionCore& core, const ViewArgs& a, const PointCloud& model, const std::string& token,
                   const std::string& source, const std::string& model_name,
                   std::shared_ptr<session::PlaybackControl> playback) {
    Views v;
    if (!a.snapshots.empty()) {
        v.snapshots = std::make_shared<view::SnapshotSink>(a.snapshots, model,
                                                           [&core](session::StatusEvent e) { core.report(std::move(e)); });
        // Pictures are rendered on this sink's thread; a few frames may wait for the disk.
        core.add_sink(v.snapshots, {"snapshots", 8});
        spdlog::info("snapshots into {}", a.snapshots);
    }
    if (a.web_enabled()) {
        view::WebViewConfig c;
        c.bind = a.ui_bind;
        c.port = a.ui_port;
        c.token = token;
        c.source = source;
        c.model_name = model_name;
        try {
            v.web = std::make_unique<view::WebView>(c, core, model, std::move(playback));
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
        v.web->start();
        spdlog::info("web view on http://{}:{}/{}", a.ui_bind, v.web->port(), token.empty() ? "" : "?token=…");
    }
    return v;
}

}  // namespace easyreg::cli
