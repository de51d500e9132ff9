#pragma once
// A plain 8-bit gray image (row-major), the form images cross library boundaries in.
#include <cstdint>
#include <string>
#include <vector>

namespace easyreg {

struct GrayImage {
    std::string name;
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels;  ///< row-major, width*height
};

/// AHAT active brightness (uint16) to 8-bit for corner detection: a robust stretch between the
/// 1st and 99th percentile of the valid pixels, so retro-reflective glints do not flatten the board.
[[nodiscard]] GrayImage normalise_active_brightness(const std::vector<std::uint16_t>& ab, int width, int height,
                                                    std::string name);

}  // namespace easyreg
