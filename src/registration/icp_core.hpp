#pragma once
// Internal to the ICP family: the correspondence search, the per-method steps and the quality
// report, shared by every variant in icp.cpp.
#include <vector>

#include "easyreg/registration/icp.hpp"

namespace easyreg::detail {

struct IcpPair {
    Vec3 src;   ///< the source point, source frame
    Vec3 p;     ///< the source point at the current pose, target frame
    Vec3 q;     ///< its nearest target point
    Vec3 n;     ///< the target normal at q (zero when the metric needs none)
    double r;   ///< residual: |p − q| (point-to-point) or n·(p − q) (point-to-plane)
    int source_index;
};

/// The source points an alignment uses (all, or an even stride) and their normals if any.
struct IcpSource {
    std::vector<Vec3> points;
    std::vector<Vec3> normals;  ///< empty or one per point
};
[[nodiscard]] IcpSource select_source(const PointCloud& source, int max_points);

/// Nearest-neighbour pairs at pose T_target_source, and for every source point that took part
/// (back-facing ones, when skipped, do not) the metric's residual to its nearest neighbour,
/// capped at the pairing distance, whether or not the pair was kept (distance, normal test).
struct PairSet {
    std::vector<IcpPair> pairs;
    std::vector<double> nn_residuals;
    std::vector<IcpPair> slot;  // scratch for the parallel search, kept to reuse its memory
    std::vector<char> state;
    std::vector<double> slot_residual;
    [[nodiscard]] int used() const { return static_cast<int>(nn_residuals.size()); }
};
void find_pairs(const IcpTarget& target, const IcpSource& source, const Pose& T_target_source,
                const IcpParams& params, PairSet& out);

/// Σ ρ(r) over the nearest-neighbour residuals, every source point counted the same way at
/// every pose, so the Anderson energy check compares like with like. (It is the energy the
/// point-to-point step majorises when no pair is dropped; for the point-to-plane step and with
/// dropped pairs it is a consistent yardstick, not a guarantee.)
[[nodiscard]] double icp_energy(const PairSet& set, const IcpParams& params, double nu_mm);

/// Weighted rigid fit of the pairs' source points onto their targets (Kabsch, det fix):
/// the point-to-point step, returned as the new T_target_source.
[[nodiscard]] Pose point_to_point_step(const std::vector<IcpPair>& pairs, const std::vector<double>& w);

/// One weighted Gauss-Newton step of the linearised point-to-plane energy about the pairs'
/// centroid (Low 2004), composed onto T_target_source.
[[nodiscard]] Pose point_to_plane_step(const std::vector<IcpPair>& pairs, const std::vector<double>& w,
                                       const Pose& T_target_source);

/// Sparse ICP's per-source-point ADMM state (Bouaziz et al.): Z absorbs outlying residuals,
/// C is the scaled dual.
struct SparseState {
    std::vector<Vec3> z, c;
    double radius_mm = 100.0;  ///< the source's extent, for the step-size test
};
/// The ADMM inner solve for fixed correspondences; returns the new T_target_source.
[[nodiscard]] Pose sparse_point_to_point_step(const std::vector<IcpPair>& pairs, const Pose& T_target_source,
                                              const IcpParams& params, SparseState& state);

/// Fills rmse, inliers, conditioning of `out` at its pose, from the last pairs found (at that
/// pose or within one converged step of it).
void fill_quality(const PairSet& last_pairs, const IcpParams& params, IcpResult& out);

}  // namespace easyreg::detail
