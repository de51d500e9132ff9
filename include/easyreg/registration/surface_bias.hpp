#pragma once
// What the depth correction leaves on the anatomy: time-of-flight's range error varies across
// the surface (tissue under the skin, the table's multipath near its contact line), which no
// offset, tilt term or rigid motion removes. The tool points sample it: each one's range error
// after the fitted correction, attached to the model's surface once the model is placed, then
// taken off along each ray wherever samples are near (easyreg/registration/incidence_correction.hpp).
// No I/O.
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

struct SurfaceBiasParams {
    double kernel_mm = 10.0;    ///< Gaussian kernel σ over the surface
    double reach_mm = 25.0;     ///< samples farther than this from a model point say nothing of it
    /// A pseudo-sample of 0 mm with this weight pulls the map to 0 where samples are few or far
    /// (one sample at the point itself counts 1).
    double prior_weight = 0.2;
};

/// Per model point: the residual range error (mm; + = the sensor still reads too far) that
/// the samples near it say — a kernel-weighted mean shrunk towards 0 — 0 beyond every
/// sample's reach. `samples_model` (model frame, mm) and `residual_mm` pair up.
[[nodiscard]] std::vector<float> surface_bias_map(const PointCloud& model, const std::vector<Vec3>& samples_model,
                                                  const std::vector<double>& residual_mm,
                                                  const SurfaceBiasParams& params = {});

}  // namespace easyreg
