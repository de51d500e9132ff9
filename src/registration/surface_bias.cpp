#include "easyreg/registration/surface_bias.hpp"

#include <algorithm>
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

SurfaceSamples surface_residuals(const IcpTarget& model, const PointCloud& scene, const Pose& T_camera_model,
                                 const Region& region, double max_distance_mm, double min_cos) {
    SurfaceSamples out;
    if (!model.cloud().has_normals()) return out;
    const Pose T_model_camera = T_camera_model.inverse();
    const double max_sq = max_distance_mm * max_distance_mm;
    for (const Vec3& p : scene.points) {
        if (!region_contains(region, p)) continue;
        const auto hit = model.neighbors().nearest(T_model_camera * p);
        if (hit.index < 0 || hit.distance_sq_mm2 > max_sq) continue;
        const auto i = static_cast<std::size_t>(hit.index);
        const Vec3 n = T_camera_model.linear() * model.cloud().normals[i];
        const Vec3 q = T_camera_model * model.cloud().points[i];
        const Vec3 ray = p.normalized();
        const double cos_ray = n.dot(ray);
        if (std::abs(cos_ray) < min_cos) continue;
        const double error_mm = n.dot(p - q) / cos_ray;
        out.at_model.push_back(T_model_camera * Vec3(p - error_mm * ray));
        out.mm.push_back(error_mm);
        out.ray_model.push_back(T_model_camera.linear() * ray);
    }
    return out;
}

double SurfaceBiasMap::weight(std::size_t i, const Vec3& ray_model) const {
    if (seen_model.size() != mm.size()) return 1.0;
    const double agree = seen_model[i].dot(ray_model);
    return std::clamp((agree - fade_cos_zero) / std::max(fade_cos_full - fade_cos_zero, 1e-9), 0.0, 1.0);
}

SurfaceBiasMap dense_surface_bias_map(const IcpTarget& model, const SurfaceSamples& samples, const SurfaceBiasParams& p) {
    if (samples.at_model.size() != samples.mm.size())
        throw std::invalid_argument("dense_surface_bias_map: samples and residuals differ in number");
    const bool rays = samples.ray_model.size() == samples.mm.size();
    const std::size_t n = model.cloud().size();
    std::vector<double> sum(n, 0.0), count(n, 0.0);
    std::vector<Vec3> ray_sum(n, Vec3::Zero());
    for (std::size_t s = 0; s < samples.at_model.size(); ++s) {
        const auto hit = model.neighbors().nearest(samples.at_model[s]);
        if (hit.index < 0) continue;
        const auto i = static_cast<std::size_t>(hit.index);
        sum[i] += samples.mm[s];
        count[i] += 1.0;
        if (rays) ray_sum[i] += samples.ray_model[s];
    }
    // Model points within reach, as many as a reach-wide disc holds at the model's spacing.
    const double spacing = std::max(model.spacing_mm(), 0.1);
    const int k = std::clamp(static_cast<int>(std::ceil(4.0 * p.dense_reach_mm * p.dense_reach_mm / (spacing * spacing))), 8, 256);
    const double reach_sq = p.dense_reach_mm * p.dense_reach_mm, inv_two_var = 1.0 / (2.0 * p.dense_kernel_mm * p.dense_kernel_mm);
    SurfaceBiasMap map;
    map.mm.assign(n, 0.0f);
    if (rays) map.seen_model.assign(n, Vec3::Zero());
    map.fade_cos_full = std::cos(p.fade_full_deg * M_PI / 180.0);
    map.fade_cos_zero = std::cos(p.fade_zero_deg * M_PI / 180.0);
    for (std::size_t j = 0; j < n; ++j) {
        double weight = p.prior_weight, total = 0.0;
        Vec3 seen = Vec3::Zero();
        for (const auto& h : model.neighbors().k_nearest(model.cloud().points[j], k)) {
            if (h.distance_sq_mm2 > reach_sq) break;
            const auto i = static_cast<std::size_t>(h.index);
            const double w = std::exp(-h.distance_sq_mm2 * inv_two_var);
            weight += w * count[i];
            total += w * sum[i];
            seen += w * ray_sum[i];
        }
        map.mm[j] = static_cast<float>(total / weight);
        if (rays && seen.norm() > 1e-12) map.seen_model[j] = seen.normalized();
    }
    return map;
}

}  // namespace easyreg
