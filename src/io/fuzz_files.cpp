// libFuzzer target for the file parsers a user or a peer feeds EasyREG beside the wire
// protocol: hl2ss's recorder file (header, configuration, packets) and the JSON codec every
// events line, config and correction file goes through (poses, points, regions). Any bytes
// must either parse or throw the parser's named error — never crash, hang or allocate
// beyond what the data holds. The first byte picks the parser.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/json_text.hpp"

namespace {

void hl2ss_recording(const std::uint8_t* data, std::size_t size) {
    // The reader takes a path: an in-memory file stands in for rm_depth_ahat.bin.
    const int fd = ::memfd_create("fuzz_hl2ss", 0);
    if (fd < 0) return;
    if (::write(fd, data, size) == static_cast<ssize_t>(size)) {
        try {
            easyreg::hl2ss::RecordingReader reader("/proc/self/fd/" + std::to_string(fd));
            while (reader.next()) {
            }
        } catch (const easyreg::InputError&) {
        }
    }
    ::close(fd);
}

void json_values(const std::uint8_t* data, std::size_t size) {
    const auto j = easyreg::parse_json_or_discarded(std::string_view(reinterpret_cast<const char*>(data), size));
    if (j.is_discarded()) return;
    try {
        (void)easyreg::region_from_json(j, "region");
    } catch (const std::invalid_argument&) {
    }
    try {
        (void)easyreg::pose_from_json(j, "pose");
    } catch (const std::invalid_argument&) {
    }
    try {
        (void)easyreg::vec3_from_json(j, "point");
    } catch (const std::invalid_argument&) {
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    if (data[0] % 2 == 0) hl2ss_recording(data + 1, size - 1);
    else json_values(data + 1, size - 1);
    return 0;
}
