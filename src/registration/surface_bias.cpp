#include "easyreg/registration/surface_bias.hpp"

#include <cmath>
#include <stdexcept>

namespace easyreg {

std::vector<float> surface_bias_map(const PointCloud& model, const std::vector<Vec3>& samples, const std::vector<double>& residual,
                                    const SurfaceBiasParams& p) {
    if (samples.size() != residual.size()) throw std::invalid_argument("surface_bias_map: samples and residuals differ in number");
    std::vector<float> map(model.size(), 0.0f);
    const double reach_sq = p.reach_mm * p.reach_mm, inv_two_var = 1.0 / (2.0 * p.kernel_mm * p.kernel_mm);
    for (std::size_t j = 0; j < model.size(); ++j) {
        double weight = p.prior_weight, sum = 0.0;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const double d_sq = (samples[i] - model.points[j]).squaredNorm();
            if (d_sq > reach_sq) continue;
            const double w = std::exp(-d_sq * inv_two_var);
            weight += w;
            sum += w * residual[i];
        }
        map[j] = static_cast<float>(sum / weight);
    }
    return map;
}

}  // namespace easyreg
