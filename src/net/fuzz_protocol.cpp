// libFuzzer target: any bytes into the stream decoder must either give messages or throw
// ProtocolError — never crash, hang or allocate beyond the per-type caps. A HELLO's camera
// block is built too (the server builds it after the token check): bad_camera or a camera.
#include <cstddef>
#include <cstdint>

#include "easyreg/net/protocol.hpp"

namespace {

void use(const easyreg::net::Message& m) {
    // Cameras up to 64 x 64 pixels: the per-pixel build is the same code at any size, and a
    // 1024 x 1024 lens model costs ~1 s under ASan, which would starve the decoder of inputs.
    const auto* h = std::get_if<easyreg::net::Hello>(&m);
    if (h && h->camera_block.size() >= 5 && (h->camera_block[1] | h->camera_block[2] << 8) * (h->camera_block[3] | h->camera_block[4] << 8) <= 4096) {
        try {
            (void)easyreg::net::build_hello_camera(h->camera_block);
        } catch (const easyreg::net::ProtocolError&) {
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    easyreg::net::StreamDecoder decoder;
    // Feed in two pieces so reassembly across reads is exercised too.
    const std::size_t half = size / 2;
    try {
        decoder.feed(data, half);
        while (auto m = decoder.next()) use(*m);
        decoder.feed(data + half, size - half);
        while (auto m = decoder.next()) use(*m);
    } catch (const easyreg::net::ProtocolError&) {
    }
    return 0;
}
