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

}  // namespace easyreg
