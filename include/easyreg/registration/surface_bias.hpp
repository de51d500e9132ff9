#pragma once
// What the depth correction leaves on the anatomy: time-of-flight's range error varies across
// the surface (tissue under the skin, the table's multipath near its contact line), which no
// offset, tilt term or rigid motion removes. The tool points sample it: each one's range error
// after the fitted correction, attached to the model's surface once the model is placed, then
// taken off along each ray wherever samples are near (easyreg/registration/incidence_correction.hpp).
// Or every pixel of a frame samples it, against the model placed where the tool points alone
// put it (surface_residuals, dense_surface_bias_map).
// No I/O.
#include <vector>

#include "easyreg/core/roi.hpp"
#include "easyreg/core/types.hpp"
#include "easyreg/registration/icp.hpp"

namespace easyreg {

struct SurfaceBiasParams {
    double kernel_mm = 10.0;    ///< Gaussian kernel σ over the surface
    double reach_mm = 25.0;     ///< samples farther than this from a model point say nothing of it
    /// A pseudo-sample of 0 mm with this weight pulls the map to 0 where samples are few or far
    /// (one sample at the point itself counts 1).
    double prior_weight = 0.2;
    /// The map from a whole frame's pixels (surface_residuals): samples are many and noisy
    /// one by one, so a narrower kernel still averages dozens of them.
    double dense_kernel_mm = 3.0;
    double dense_reach_mm = 6.0;
    /// surface_residuals' min_cos for the dense map: rays down to 84° from the normal, since a
    /// near-cylinder's roll is set by its grazing sides, where the bias is largest.
    double dense_min_cos = 0.1;
    /// The dense map holds what the fit's view left (the incidence law's misfit, the table's
    /// multipath), not only what the surface carries: it counts fully where a ray meets the
    /// surface within fade_full_deg of the fit's ray there, not at all beyond fade_zero_deg.
    double fade_full_deg = 30.0;
    double fade_zero_deg = 60.0;
};

/// What the correction left, per model point, and where it holds.
struct SurfaceBiasMap {
    std::vector<float> mm;         ///< one per model point; + = the sensor still reads too far
    std::vector<Vec3> seen_model;  ///< the mean ray each value was measured along (model frame,
                                   ///< unit; zero where none); empty: it holds from every view
    /// The cosines of SurfaceBiasParams' fade angles (dense_surface_bias_map sets them).
    double fade_cos_full = 1.0, fade_cos_zero = 0.0;
    [[nodiscard]] bool empty() const { return mm.empty(); }
    /// How much of point `i`'s value a ray along `ray_model` (unit, model frame) takes: 1 within
    /// the fade's full angle of the ray it was measured along, falling linearly in cos to 0 at its zero angle.
    [[nodiscard]] double weight(std::size_t i, const Vec3& ray_model) const;
};

/// Range errors sampled on the model's surface: where each sample lies (model frame, mm) and
/// its error (mm; + = the sensor reads too far).
struct SurfaceSamples {
    std::vector<Vec3> at_model;
    std::vector<double> mm;
    std::vector<Vec3> ray_model;  ///< each sample's ray (model frame, unit); may be empty
};

/// Per model point: the residual range error (mm; + = the sensor still reads too far) that
/// the samples near it say — a kernel-weighted mean shrunk towards 0 — 0 beyond every
/// sample's reach. `samples_model` (model frame, mm) and `residual_mm` pair up.
[[nodiscard]] std::vector<float> surface_bias_map(const PointCloud& model, const std::vector<Vec3>& samples_model,
                                                  const std::vector<double>& residual_mm,
                                                  const SurfaceBiasParams& params = {});

/// Every scene point's range error against the model placed at `T_camera_model`: the range
/// along its ray past the plane of the nearest model point (+ = too far), sampled where the
/// ray meets that plane. Only points inside `region` (camera frame), within
/// `max_distance_mm` of the model and not grazing it (|cos θ| ≥ `min_cos`: a grazing ray's
/// range error is mostly the surface's tilt times the pose's own error).
[[nodiscard]] SurfaceSamples surface_residuals(const IcpTarget& model, const PointCloud& scene_camera,
                                               const Pose& T_camera_model, const Region& region,
                                               double max_distance_mm = 5.0, double min_cos = 0.5);

/// The map from many samples (a frame's pixels): each sample counts at its nearest model
/// point, then every model point takes the Gaussian-weighted (σ dense_kernel_mm) mean over the
/// model points within dense_reach_mm, shrunk towards 0 by prior_weight; 0 beyond reach. With
/// the samples' rays, the map also holds the mean ray each value was measured along.
[[nodiscard]] SurfaceBiasMap dense_surface_bias_map(const IcpTarget& model, const SurfaceSamples& samples,
                                                    const SurfaceBiasParams& params = {});

}  // namespace easyreg
