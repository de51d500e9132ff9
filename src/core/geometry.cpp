#include <cmath>

#include "easyreg/core/frame.hpp"
#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

Aabb bounding_box(const std::vector<Vec3>& points) {
    Aabb box;
    for (const auto& p : points) box.extend(p);
    return box;
}

PointCloud transformed(const PointCloud& cloud, const Pose& T_to_from) {
    PointCloud out;
    out.points.reserve(cloud.points.size());
    for (const auto& p : cloud.points) out.points.push_back(T_to_from * p);
    out.normals.reserve(cloud.normals.size());
    for (const auto& n : cloud.normals) out.normals.push_back(T_to_from.linear() * n);
    return out;
}

double rotation_angle_deg(const Eigen::Matrix3d& R) {
    const double c = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
    return std::acos(c) * 180.0 / M_PI;
}

PoseError pose_error(const Pose& a, const Pose& b, const Vec3& c) {
    return {(a * c - b * c).norm(), rotation_angle_deg(a.linear() * b.linear().transpose())};
}

bool region_contains(const Region& region, const Vec3& p) {
    if (const auto* s = std::get_if<SphereRegion>(&region))
        return (p - s->center_mm).squaredNorm() <= s->radius_mm * s->radius_mm;
    if (const auto* b = std::get_if<BoxRegion>(&region)) {
        const Vec3 q = b->T_frame_box.inverse() * p;
        return (q.cwiseAbs().array() <= b->half_extent_mm.array()).all();
    }
    return true;
}

Region transform_region(const Region& region_in_a, const Pose& T_b_a) {
    if (const auto* s = std::get_if<SphereRegion>(&region_in_a))
        return SphereRegion{T_b_a * s->center_mm, s->radius_mm};
    if (const auto* b = std::get_if<BoxRegion>(&region_in_a))
        return BoxRegion{T_b_a * b->T_frame_box, b->half_extent_mm};
    return region_in_a;
}

Frame Frame::blank(int width, int height, std::uint16_t fill_depth) {
    Frame f;
    f.width = width;
    f.height = height;
    f.depth_mm.assign(f.pixel_count(), fill_depth);
    f.active_brightness.assign(f.pixel_count(), 0);
    return f;
}

FrameStats frame_stats(const Frame& frame) {
    FrameStats s;
    std::uint16_t lo = 0xffff, hi = 0;
    for (std::uint16_t d : frame.depth_mm) {
        if (is_valid_depth(d)) {
            ++s.valid;
            lo = std::min(lo, d);
            hi = std::max(hi, d);
        } else if (d == depth_code::kLowSignal) {
            ++s.low_signal;
        } else if (d == depth_code::kOutsideIllumination) {
            ++s.outside_illumination;
        } else if (d == depth_code::kNoReturn) {
            ++s.no_return;
        } else {
            ++s.other_invalid;
        }
    }
    if (s.valid > 0) {
        s.min_depth_mm = lo;
        s.max_depth_mm = hi;
    }
    return s;
}

}  // namespace easyreg
