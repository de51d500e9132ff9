// libFuzzer target for the session configuration file (`serve --config`, `replay --config`,
// docs/cli.md): any bytes must either apply or throw InputError naming the file and the key —
// never crash or hang (deeply nested JSON included).
#include <cstddef>
#include <cstdint>

#include "easyreg/core/errors.hpp"
#include "easyreg/net/session_config.hpp"
#include "mem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static easyreg::fuzz::MemFile file("config.json");
    if (!file.set(data, size)) return 0;
    try {
        easyreg::net::SessionConfig config;
        easyreg::net::apply_config_file(file.path().string(), config);
    } catch (const easyreg::InputError&) {
    }
    return 0;
}
