#include "easyreg/core/camera_check.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace easyreg {
namespace {

bool usable(const Eigen::Vector3f& r) {
    return r.allFinite() && r.z() > 0.0f && std::abs(r.squaredNorm() - 1.0f) < 1e-3f;
}

std::string percent(double f) { return std::to_string(static_cast<int>(std::lround(100.0 * f))) + " %"; }

/// Median angle (deg) between horizontally and vertically neighbouring rays over a grid of
/// samples in the central half of the image, or NaN when no sample has both neighbours.
double median_pixel_pitch_deg(const CameraModel& camera) {
    const auto& rays = camera.pixel_rays();
    const int w = camera.width(), h = camera.height();
    auto at = [&](int u, int v) -> const Eigen::Vector3f& { return rays[static_cast<std::size_t>(v) * w + u]; };
    std::vector<double> pitch;
    for (int j = 1; j <= 8; ++j)
        for (int i = 1; i <= 8; ++i) {
            const int u = std::min(w - 2, w / 4 + i * w / 18), v = std::min(h - 2, h / 4 + j * h / 18);
            const auto& r = at(u, v);
            for (const auto& n : {at(u + 1, v), at(u, v + 1)})
                if (usable(r) && usable(n))
                    pitch.push_back(std::acos(std::clamp<double>(r.dot(n), -1.0, 1.0)) * 180.0 / M_PI);
        }
    if (pitch.empty()) return std::nan("");
    std::nth_element(pitch.begin(), pitch.begin() + static_cast<std::ptrdiff_t>(pitch.size() / 2), pitch.end());
    return pitch[pitch.size() / 2];
}

}  // namespace

std::optional<std::string> camera_usability_problem(const CameraModel& camera, const CameraUsabilityLimits& limits) {
    const auto& rays = camera.pixel_rays();
    if (rays.empty()) return "it has no pixels";
    const auto mapped = static_cast<double>(std::count_if(rays.begin(), rays.end(), usable));
    const double fraction = mapped / static_cast<double>(rays.size());
    if (fraction < limits.min_mapped_fraction)
        return "it maps a usable ray at " + percent(fraction) + " of its " + std::to_string(rays.size()) +
               " pixels (at least " + percent(limits.min_mapped_fraction) + " needed): non-finite or degenerate coefficients?";
    const double pitch = median_pixel_pitch_deg(camera);
    if (!(pitch >= limits.min_pixel_pitch_deg && pitch <= limits.max_pixel_pitch_deg))
        return "neighbouring pixels' rays are " + (std::isnan(pitch) ? std::string("undefined") : std::to_string(pitch) + " deg") +
               " apart near the image centre (a real depth camera: " + std::to_string(limits.min_pixel_pitch_deg) + " to " +
               std::to_string(limits.max_pixel_pitch_deg) + " deg): the focal length or ray table is degenerate";
    return std::nullopt;
}

}  // namespace easyreg
