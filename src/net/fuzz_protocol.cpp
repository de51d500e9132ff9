// libFuzzer target: any bytes into the stream decoder must either give messages or throw
// ProtocolError — never crash, hang or allocate beyond the per-type caps.
#include <cstddef>
#include <cstdint>

#include "easyreg/net/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    easyreg::net::StreamDecoder decoder;
    // Feed in two pieces so reassembly across reads is exercised too.
    const std::size_t half = size / 2;
    try {
        decoder.feed(data, half);
        while (decoder.next()) {
        }
        decoder.feed(data + half, size - half);
        while (decoder.next()) {
        }
    } catch (const easyreg::net::ProtocolError&) {
    }
    return 0;
}
