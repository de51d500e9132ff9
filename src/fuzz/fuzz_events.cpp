// libFuzzer target for a recording's events file (`<REC>.events.jsonl`, docs/recording.md,
// "Events"), which `replay` and the C# client's tests read: any bytes must either read or
// throw InputError naming the file and line — never crash or hang (deeply nested JSON
// included).
#include <cstddef>
#include <cstdint>

#include "easyreg/core/errors.hpp"
#include "easyreg/session/events_file.hpp"
#include "mem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static easyreg::fuzz::MemFile file("input.ereg.events.jsonl");
    if (!file.set(data, size)) return 0;
    try {
        (void)easyreg::session::read_events(file.dir() / "input.ereg");
    } catch (const easyreg::InputError&) {
    }
    return 0;
}
