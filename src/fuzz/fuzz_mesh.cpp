// libFuzzer target for the surface readers behind `prepare`, `simulate` and `serve --model`:
// PLY (ASCII and binary), STL (ASCII and binary), OBJ and PCD, through read_surface so the
// mesh checks run too. The first byte picks the format. Any bytes must either read or throw
// InputError naming the file — never crash, hang, or allocate from a claimed count the file
// cannot hold.
#include <cstddef>
#include <cstdint>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "mem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static easyreg::fuzz::MemFile files[] = {easyreg::fuzz::MemFile("input.ply"), easyreg::fuzz::MemFile("input.stl"),
                                             easyreg::fuzz::MemFile("input.obj"), easyreg::fuzz::MemFile("input.pcd")};
    if (size == 0) return 0;
    auto& file = files[data[0] % 4];
    if (!file.set(data + 1, size - 1)) return 0;
    try {
        (void)easyreg::read_surface(file.path());
    } catch (const easyreg::InputError&) {
    }
    return 0;
}
