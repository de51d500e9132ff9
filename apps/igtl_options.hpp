#pragma once
// `--igtl-port`, `--igtl-bind`, `--igtl-scene-hz` for `serve` and `replay`: the OpenIGTLink
// sink (docs/slicer.md), added to the session core the same way by both.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "easyreg/igtl/igtl_sink.hpp"
#include "easyreg/session/session_core.hpp"

namespace easyreg::cli {

struct IgtlArgs {
    int port = -1;  ///< -1: no OpenIGTLink output
    std::string bind = "127.0.0.1";
    double scene_hz = 2.0;
    [[nodiscard]] bool enabled() const { return port >= 0; }
};

void add_igtl_options(CLI::App& cmd, IgtlArgs& args);
/// Starts the OpenIGTLink server and adds it to `core` (null when not enabled). Warns when it
/// listens beyond loopback: OpenIGTLink has no authentication.
std::shared_ptr<igtl::IgtlSink> attach_igtl(session::SessionCore& core, const IgtlArgs& args, const PointCloud& model);

}  // namespace easyreg::cli
