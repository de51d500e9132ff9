#include "easyreg/core/image.hpp"

#include <algorithm>

namespace easyreg {

GrayImage normalise_active_brightness(const std::vector<std::uint16_t>& ab, int w, int h, std::string name) {
    GrayImage g{std::move(name), w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h, 0)};
    std::vector<std::uint16_t> valid;
    for (auto v : ab)
        if (v > 0) valid.push_back(v);
    if (valid.empty()) return g;
    auto pct = [&](double q) {
        const auto k = static_cast<std::size_t>(q * static_cast<double>(valid.size() - 1));
        std::nth_element(valid.begin(), valid.begin() + k, valid.end());
        return static_cast<double>(valid[k]);
    };
    const double lo = pct(0.01), hi = std::max(pct(0.99), lo + 1.0);
    for (std::size_t i = 0; i < ab.size() && i < g.pixels.size(); ++i)
        g.pixels[i] = static_cast<std::uint8_t>(std::clamp((ab[i] - lo) / (hi - lo) * 255.0, 0.0, 255.0));
    return g;
}

}  // namespace easyreg
