#include "easyreg/bench/icp_pairs.hpp"

#include <algorithm>
#include <random>
#include <stdexcept>

#include "easyreg/registration/icp.hpp"

namespace easyreg::bench {
namespace {

Vec3 random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> g(0.0, 1.0);
    Vec3 v(g(rng), g(rng), g(rng));
    return v.normalized();
}

double quantile_of(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

PointCloud slab(const PointCloud& c, const Vec3& dir, double lo, double hi) {
    PointCloud out;
    for (std::size_t i = 0; i < c.size(); ++i) {
        const double s = dir.dot(c.points[i]);
        if (s < lo || s > hi) continue;
        out.points.push_back(c.points[i]);
        if (c.has_normals()) out.normals.push_back(c.normals[i]);
    }
    return out;
}

}  // namespace

IcpPair make_icp_pair(const PointCloud& target_set, const PointCloud& source_set, const IcpPairSpec& s) {
    if (!target_set.has_normals() || !source_set.has_normals() || target_set.size() < 100)
        throw std::invalid_argument("ICP pair: both sets need normals and at least 100 points");
    if (!(s.partial_fraction > 0 && s.partial_fraction <= 1 && s.overlap >= 0 && s.overlap <= 1))
        throw std::invalid_argument("ICP pair: fractions out of range");
    if (!(s.noise_sigma_mm >= 0.0)) throw std::invalid_argument("ICP pair: noise sigma must be >= 0");
    std::mt19937_64 rng(s.seed * 7919u + 17u);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const Vec3 dir = random_unit(rng);
    std::vector<double> proj;
    for (const auto& p : target_set.points) proj.push_back(dir.dot(p));
    // Slab limits as quantiles of the global set: [a, a+f] for the source, shifted by
    // (1−overlap)·f for the target, in a random order along the direction.
    const double f = s.partial_fraction;
    const double shift = (1.0 - s.overlap) * f;
    const double a = uni(rng) * std::max(0.0, 1.0 - f - shift);
    const bool target_first = uni(rng) < 0.5;
    const double src_lo = target_first ? a + shift : a, tgt_lo = target_first ? a : a + shift;
    IcpPair pair;
    pair.target = slab(target_set, dir, quantile_of(proj, tgt_lo), quantile_of(proj, std::min(1.0, tgt_lo + f)));
    PointCloud src = slab(source_set, dir, quantile_of(proj, src_lo), quantile_of(proj, std::min(1.0, src_lo + f)));
    if (s.noise_sigma_mm > 0.0) {  // σ = 0 is a noise-free pair (normal_distribution needs σ > 0)
        std::normal_distribution<double> noise(0.0, s.noise_sigma_mm);
        for (auto& p : src.points) p += Vec3(noise(rng), noise(rng), noise(rng));
    }
    // Normals as a sensor pipeline would have them: PCA on the noisy points, sided like the truth.
    const std::vector<Vec3> true_normals = src.normals;
    src.normals.clear();
    const IcpTarget est(src, s.normal_neighbors);
    src.normals = est.cloud().normals;
    for (std::size_t i = 0; i < src.size(); ++i)
        if (src.normals[i].dot(true_normals[i]) < 0) src.normals[i] = -src.normals[i];

    // Move the source away: rotation about its centroid plus a small translation.
    Vec3 c = Vec3::Zero();
    for (const auto& p : src.points) c += p;
    c /= static_cast<double>(std::max<std::size_t>(1, src.size()));
    Pose T_source_target = Pose::Identity();
    T_source_target.linear() = Eigen::AngleAxisd(s.rotation_deg * M_PI / 180.0, random_unit(rng)).toRotationMatrix();
    T_source_target.translation() = c - T_source_target.linear() * c + random_unit(rng) * s.max_translation_mm * uni(rng);
    pair.source = transformed(src, T_source_target);
    pair.T_target_source_true = T_source_target.inverse();
    return pair;
}

double rmse_against_truth(const PointCloud& source, const Pose& T_est, const Pose& T_true) {
    if (source.empty()) return 0.0;
    double ss = 0.0;
    for (const auto& p : source.points) ss += (T_est * p - T_true * p).squaredNorm();
    return std::sqrt(ss / static_cast<double>(source.size()));
}

double composite_score(double e, double e_max, double t, double t_max, double lambda) {
    const double en = e_max > 0 ? e / e_max : 0.0;
    const double tn = t_max > 0 ? t / t_max : 0.0;
    return 100.0 * (1.0 - (lambda * en + (1.0 - lambda) * tn));
}

}  // namespace easyreg::bench
