#pragma once
// `--snapshots DIR`, `--ui-port`, `--ui-bind` for `serve` and `replay`: the pictures of the
// session (docs/visual-check.md), added to the session core the same way by both.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "easyreg/session/session_core.hpp"
#include "easyreg/view/snapshot_sink.hpp"
#include "easyreg/view/web_view.hpp"

namespace easyreg::cli {

struct ViewArgs {
    std::string snapshots;  ///< directory; empty: no snapshots
    int ui_port = -1;       ///< -1: no web view
    std::string ui_bind = "127.0.0.1";
    [[nodiscard]] bool web_enabled() const { return ui_port >= 0; }
};

void add_view_options(CLI::App& cmd, ViewArgs& args);

struct Views {
    std::shared_ptr<view::SnapshotSink> snapshots;
    std::unique_ptr<view::WebView> web;
};

/// Adds the snapshot sink and the web view to `core` (each when asked for) and starts the web
/// view. `token` is the command's --token (the web view's rule beyond loopback is the same).
/// Throws UsageError / OutputError naming the flag.
Views attach_views(session::SessionCore& core, const ViewArgs& args, const PointCloud& model, const std::string& token,
                   const std::string& source, const std::string& model_name,
                   std::shared_ptr<session::PlaybackControl> playback = nullptr);

}  // namespace easyreg::cli
