#include "easyreg/core/depth_correction.hpp"

#include "easyreg/core/stats.hpp"

namespace easyreg {

PointCloud apply_depth_correction(const DepthCorrection& c, const PointCloud& measured) {
    PointCloud out = measured;
    const bool normals = measured.has_normals();
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (!region_contains(c.region, measured.points[i])) continue;
        out.points[i] = c.apply(measured.points[i]);
        if (normals) out.normals[i] = c.T_corrected_measured.linear() * measured.normals[i];
    }
    return out;
}

double PointErrors::median_mm() const { return median(distance_mm); }

}  // namespace easyreg
