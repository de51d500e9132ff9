#include "easyreg/core/stats.hpp"

#include <algorithm>

namespace easyreg {

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    // Linear time (selection, not a sort): the ICP schedule takes a median every iteration.
    const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(pos);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
    const double below = v[lo];
    if (lo + 1 >= v.size()) return below;
    const double above = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());
    return below + (pos - static_cast<double>(lo)) * (above - below);
}

}  // namespace easyreg
