#pragma once
// `serve --config` / `replay --config`: a JSON file overriding pipeline, gate and server
// settings (docs/cli.md lists the keys). Unknown keys are refused by name.
#include <string>

#include "easyreg/net/server.hpp"
#include "easyreg/tracking/pipeline.hpp"

namespace easyreg::net {

struct SessionConfig {
    PipelineParams pipeline;
    ServerConfig server;
};

/// Applies the file's keys on top of `config`. Throws InputError naming the file and key.
void apply_config_file(const std::string& path, SessionConfig& config);

}  // namespace easyreg::net
