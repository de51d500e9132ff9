#pragma once
// The human-in-the-loop region of interest: only scene points inside it are registered.
#include <cstdint>
#include <variant>

#include "easyreg/core/types.hpp"

namespace easyreg {

struct SphereRegion {
    Vec3 center_mm = Vec3::Zero();
    double radius_mm = 0.0;
};

/// An oriented box: `T_frame_box` places the box (centred at its origin) in the cloud's frame.
struct BoxRegion {
    Pose T_frame_box = Pose::Identity();
    Vec3 half_extent_mm = Vec3::Zero();
};

/// Which frame a region (or tool points) from the headset is given in.
enum class RegionFrame : std::uint8_t { camera = 0, world = 1 };

/// No region (everything), a sphere or a box, in the frame of the points it is applied to.
using Region = std::variant<std::monostate, SphereRegion, BoxRegion>;

[[nodiscard]] bool region_contains(const Region& region, const Vec3& p);

/// The region expressed in another frame: points p_b = T_b_a * p_a.
[[nodiscard]] Region transform_region(const Region& region_in_a, const Pose& T_b_a);

}  // namespace easyreg
