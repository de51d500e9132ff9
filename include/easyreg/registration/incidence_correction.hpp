#pragma once
// The depth correction's incidence term (DepthCorrection::incidence_mm) applied against the
// placed model: a time-of-flight range error that grows with the surface's tilt to the ray
// needs the true surface's normal, which the model at a pose near the truth gives without the
// measured surface's noise. Applied before each refinement from that refinement's start pose.
// No I/O.
#include "easyreg/core/depth_correction.hpp"
#include "easyreg/core/types.hpp"
#include "easyreg/registration/icp.hpp"
#include "easyreg/registration/surface_bias.hpp"

namespace easyreg {

/// Scene points (camera frame, mm) each moved towards the camera along its ray by
/// correction.incidence_range_mm(cos θ), θ between the ray and the normal (camera frame) of the
/// model point nearest to it with the model at `T_camera_model`. Points outside the
/// correction's region, points with no model point
/// within `max_distance_mm` and every point when incidence_mm is 0 are unchanged; normals are
/// kept.
/// With `surface_bias` (one value per model point: surface_bias.hpp), that point's residual
/// range error is taken off too, as much of it as the ray's view lets hold (SurfaceBiasMap::weight).
[[nodiscard]] PointCloud remove_incidence_bias(const IcpTarget& model, PointCloud scene_camera,
                                               const Pose& T_camera_model, const DepthCorrection& correction,
                                               const SurfaceBiasMap* surface_bias = nullptr,
                                               double max_distance_mm = 10.0);

}  // namespace easyreg
