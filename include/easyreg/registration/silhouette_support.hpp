#pragma once
// How much of what the camera sees where the model is the model explains. The quality gate
// judges a pose by the share of the model box's scene points that land on the model; a long
// bone lying on the table fills little of its own axis-aligned box, the rest of which is
// table, and right poses of the tibia score 0.26-0.31 there against the gate's 0.3 (it never
// registered from 800 mm). Here only the scene points inside the model's silhouette as the
// camera sees it at the pose count: those in the box either land on the model or contradict
// it (a hand lying on the anatomy), those beyond it were seen through where the model should
// be (a pose slid off the anatomy). Points in front of the box belong to an occluder: what is
// left of the model may still be right, and how much is left is the support test's question.
// No I/O.
#include "easyreg/core/types.hpp"

namespace easyreg {

class IcpTarget;

struct SilhouetteSupportParams {
    double inlier_mm = 3.0;      ///< a point this close to the model's surface (along its normal) lands on it
    double box_margin_mm = 5.0;  ///< the model box the tracked scene is cropped to is grown by this much
    /// The silhouette's cells, in model point spacings at the model's depth; a closing (grow
    /// by one cell, shrink by one) fills the gaps between samples.
    double cell_spacings = 1.5;
};

struct SilhouetteSupport {
    int covered = 0;   ///< scene points inside the silhouette that count (not an occluder's)
    int on_model = 0;  ///< of those, the ones on the model's surface
    [[nodiscard]] double fraction() const { return covered > 0 ? static_cast<double>(on_model) / covered : 0.0; }
};

/// `scene_camera` (camera frame, mm): every point that could show the model, before any crop
/// to its box; `model_box` the model's box in the model frame; the model at `T_camera_model`.
[[nodiscard]] SilhouetteSupport silhouette_support(const IcpTarget& model, const Aabb& model_box,
                                                   const PointCloud& scene_camera, const Pose& T_camera_model,
                                                   const SilhouetteSupportParams& params = {});

}  // namespace easyreg
