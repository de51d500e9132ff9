#pragma once
// The paper's retro-reflective reference for AHAT depth accuracy: tape patches read true, so
// the plane fitted to a patch's points is the reference for the surface around it, and the
// error of each surrounding point is its distance from that plane along the camera's view.
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

struct DepthAccuracyParams {
    double radius_mm = 20.0;       ///< surrounding points within this of the patch's edge, mm
    double tape_min_ab = 5000.0;   ///< active brightness of retro-reflective tape (it saturates)
    int min_tape_pixels = 20;      ///< smaller bright blobs are glints, not patches
    int guard_pixels = 2;          ///< ring of pixels around the tape left out (mixed edges)
    double max_plane_rmse_mm = 2.0;///< a patch whose points are not flat is not a reference
};

/// One tape patch in one frame.
struct PatchAccuracy {
    Vec3 centre_mm = Vec3::Zero();    ///< camera frame, of the tape's points
    int tape_pixels = 0;
    double plane_rmse_mm = 0.0;       ///< the tape points about their plane
    std::vector<double> delta_mm;     ///< per surrounding point: signed, > 0 reads too far
    double median_mm = 0.0, q1_mm = 0.0, q3_mm = 0.0;
    double mean_mm = 0.0;  ///< depth is whole millimetres: with noise the mean is free of that step
};

/// Segments the frame's tape patches (connected bright regions), fits each one's plane, and
/// measures the surrounding surface (within `radius_mm` of the patch's edge, outside the tape
/// and its guard ring) against it. Patches that are too small, not flat, or with no
/// surrounding points are left out.
[[nodiscard]] std::vector<PatchAccuracy> evaluate_depth_accuracy(const Frame& frame, const CameraModel& camera,
                                                                 const DepthAccuracyParams& params = {});

}  // namespace easyreg
