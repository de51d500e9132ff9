#include "easyreg/core/median_frame.hpp"

#include <algorithm>
#include <stdexcept>

namespace easyreg {

Frame median_depth_frame(const std::vector<Frame>& frames) {
    if (frames.empty()) throw std::invalid_argument("median frame: no frames");
    Frame median = frames.front();
    std::vector<const Frame*> same_size;
    for (const Frame& f : frames)
        if (f.width == median.width && f.height == median.height && f.depth_mm.size() == median.depth_mm.size())
            same_size.push_back(&f);
    std::vector<std::uint16_t> readings;
    for (std::size_t i = 0; i < median.depth_mm.size(); ++i) {
        readings.clear();
        for (const Frame* f : same_size)
            if (is_valid_depth(f->depth_mm[i])) readings.push_back(f->depth_mm[i]);
        if (2 * readings.size() <= same_size.size()) {  // invalid in most frames
            median.depth_mm[i] = depth_code::kNoReturn;
            continue;
        }
        std::nth_element(readings.begin(), readings.begin() + readings.size() / 2, readings.end());
        median.depth_mm[i] = readings[readings.size() / 2];
    }
    return median;
}

}  // namespace easyreg
