// libFuzzer target for the camera and depth-correction files `serve`, `simulate`, `replay`
// and `calibrate` read: a unit-ray table (.npy), a camera JSON, an .ecam, the calibration
// YAML, a depth-correction JSON and a tool-points CSV. The first byte picks the file. Any
// bytes must either load or throw InputError naming the file — never crash, hang or size an
// allocation from a claimed shape the file cannot hold.
#include <cstddef>
#include <cstdint>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "mem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using easyreg::fuzz::MemFile;
    static MemFile files[] = {MemFile("rays.npy"), MemFile("camera.json"), MemFile("camera.ecam"),
                              MemFile("camera.yaml"), MemFile("correction.json"), MemFile("tool_points.csv")};
    if (size == 0) return 0;
    const int which = data[0] % 6;
    auto& file = files[which];
    if (!file.set(data + 1, size - 1)) return 0;
    try {
        if (which < 4) (void)easyreg::load_camera(file.path());
        else if (which == 4) (void)easyreg::load_depth_correction(file.path());
        else (void)easyreg::read_tool_points_csv(file.path());
    } catch (const easyreg::InputError&) {
    }
    return 0;
}
