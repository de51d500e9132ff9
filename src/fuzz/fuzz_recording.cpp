// libFuzzer target for EasyREG's own recordings (.ereg, docs/recording.md): the header (camera
// block, metadata) and every frame record. Any bytes must either read or throw InputError
// naming the file — never crash, hang, or allocate beyond what the file holds (a record's
// claimed width x height, the metadata length and the camera's ray table are all checked
// against the bytes there before anything is sized from them).
#include <cstddef>
#include <cstdint>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/recording.hpp"
#include "mem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static easyreg::fuzz::MemFile file("input.ereg");
    if (!file.set(data, size)) return 0;
    try {
        easyreg::RecordingReader reader(file.path());
        (void)reader.metadata_json();
        while (reader.next()) {
        }
        (void)reader.damage().describe();
    } catch (const easyreg::InputError&) {
    }
    return 0;
}
