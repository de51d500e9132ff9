#pragma once
// The paper's local-registration test set ("Simulation Experiment"): a global point set per
// anatomy, a partial selection cut by a random plane with Gaussian noise, pairs at a given
// overlap and relative rotation. Also the paper's composite score.
#include <cstdint>

#include "easyreg/core/types.hpp"

namespace easyreg::bench {

struct IcpPairSpec {
    double partial_fraction = 0.5;   ///< each cloud keeps this share of the surface
    double overlap = 0.6;            ///< share of the source's slab that the target also covers
    double noise_sigma_mm = 0.33;    ///< isotropic Gaussian noise on the source points
    double rotation_deg = 20.0;      ///< relative rotation, about a random axis through the centroid
    double max_translation_mm = 5.0; ///< plus a random translation up to this length
    int normal_neighbors = 10;       ///< source normals are re-estimated from the noisy points
    std::uint64_t seed = 1;
};

struct IcpPair {
    PointCloud target;             ///< target frame (= model frame), exact normals
    PointCloud source;             ///< source frame, noisy, estimated normals
    Pose T_target_source_true = Pose::Identity();
};

/// `target_set`: the global set (model frame, normals). `source_set`: an independent sample of
/// the same surface, so no source point coincides with a target point. Both clouds are slabs
/// between two parallel planes of a random direction: the source covers `partial_fraction` of
/// the set's extent along it, the target the same amount shifted so that `overlap` of the
/// source's slab is shared.
[[nodiscard]] IcpPair make_icp_pair(const PointCloud& target_set, const PointCloud& source_set,
                                    const IcpPairSpec& spec);

/// RMS distance between the source points placed by `T_estimate` and by `T_true` (mm).
[[nodiscard]] double rmse_against_truth(const PointCloud& source, const Pose& T_estimate, const Pose& T_true);

/// The paper's S_m = 100·[1 − (λ·E/E_max + (1−λ)·T/T_max)]: 0 for a method that is the least
/// accurate and the slowest, approaching 100 as its error and time approach zero relative to
/// the worst. λ = 0.7 scores registration, 0.15 tracking.
[[nodiscard]] double composite_score(double median_rmse, double max_median_rmse, double median_time,
                                     double max_median_time, double lambda);

}  // namespace easyreg::bench
