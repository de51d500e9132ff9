// libFuzzer target for what a headset running hl2ss sends `serve --hl2ss`: AHAT packets (the
// 12-byte header, a SAME + RAW payload and the rig pose) and the mode-2 calibration reply.
// Any bytes must give a frame, a calibration or InputError / StreamError's text — never a
// crash, a hang or an allocation the header did not justify. The first byte picks which.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "easyreg/core/camera_check.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/net/hl2ss_wire.hpp"

namespace {

/// As Hl2ssSource reads a packet: the header's size is checked before anything is read, then
/// the payload and the 16-float pose follow. Short inputs are zero-padded so the decoder itself
/// is reached (the fuzzer rarely guesses a 1 MB payload).
void packet(const std::uint8_t* data, std::size_t size) {
    std::vector<std::uint8_t> payload(easyreg::hl2ss::kLosslessPayloadBytes, 0);
    float pose[16] = {};
    const std::size_t pose_bytes = std::min(size, sizeof pose);
    std::memcpy(pose, data, pose_bytes);
    std::memcpy(payload.data(), data + pose_bytes, std::min(size - pose_bytes, payload.size()));
    try {
        (void)easyreg::hl2ss::decode_ahat_packet(1, payload.data(), payload.size(), pose, "fuzz");
    } catch (const easyreg::InputError&) {
    }
}

/// The calibration reply: a fixed-size block of floats (rays, extrinsics, scale, alias, maps).
void calibration(const std::uint8_t* data, std::size_t size) {
    std::vector<std::uint8_t> reply(easyreg::hl2ss::kCalibrationBytes, 0);
    // Spread the input over the block: ray table start, extrinsics, scale and alias.
    std::memcpy(reply.data(), data, std::min(size, reply.size()));
    static const auto dir = std::filesystem::temp_directory_path() / ("fuzz_hl2ss_" + std::to_string(::getpid()));
    try {
        const auto c = easyreg::hl2ss::save_and_load_calibration(reply, dir);
        (void)easyreg::camera_usability_problem(*c.camera);
    } catch (const easyreg::InputError&) {
    } catch (const std::invalid_argument&) {  // a table the camera model refuses
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    // The calibration writes and reads back 4 MB and builds a 512 x 512 camera (~0.3 s under
    // ASan): one input in 16, so the packet decoder gets most of the time.
    if (data[0] % 16 == 1) calibration(data + 1, size - 1);
    else packet(data + 1, size - 1);
    return 0;
}
