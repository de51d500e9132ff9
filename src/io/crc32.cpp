#include <zlib.h>

#include "easyreg/io/byte_io.hpp"

namespace easyreg::detail {

std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc) {
    // zlib's CRC-32 (IEEE 802.3, the one every tool's crc32 reports), in chunks for n > 4 GiB.
    uLong c = crc;
    while (n > 0) {
        const auto chunk = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
        c = ::crc32(c, data, chunk);
        data += chunk;
        n -= chunk;
    }
    return static_cast<std::uint32_t>(c);
}

}  // namespace easyreg::detail
