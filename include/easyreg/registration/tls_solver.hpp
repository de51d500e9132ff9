#pragma once
// Our implementation of the TEASER++ method (Yang, Shi, Carlone, "TEASER: Fast and Certifiable
// Point Cloud Registration", T-RO 2020) with the paper's correspondence weights w_ij in every
// stage: translation-invariant pairwise measurements, optional TLS scale by adaptive voting,
// maximum-clique inlier selection, GNC-TLS rotation, component-wise TLS translation.
//
// Model: dst_i = s·R·src_i + t + noise (|noise| <= noise_bound) for inliers.
#include <string>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

struct TlsSolverParams {
    double noise_bound_mm = 3.0;     ///< ε: largest residual of an inlier correspondence
    bool estimate_scale = false;     ///< CT and sensor are both in mm: scale 1 unless asked
    double cbar2 = 1.0;              ///< TLS truncation (c² in the paper), in units of the bound
    double clique_time_budget_ms = 10.0;  ///< exact max-clique search, then its best so far
    std::uint64_t clique_node_budget = 0; ///< also stop after this many search nodes (0: none); deterministic
    double gnc_factor = 1.4;         ///< GNC-TLS continuation: μ grows by this each iteration
    int gnc_max_iterations = 100;
    double gnc_cost_threshold = 1e-12;
    int max_rotation_measurements = 5000;  ///< clique pairs fed to GNC (evenly subsampled)
    // Failure awareness.
    int min_clique_size = 6;          ///< fewer mutually consistent correspondences: no answer
    /// The clique must also beat what chance gives: a random graph of the same size and edge
    /// density has cliques of about 2·ln(n)/ln(1/density); require this many more than that
    /// (checked from 50 correspondences up, where the estimate means something).
    double chance_clique_margin = 2.0;
    int min_inliers = 6;              ///< correspondences the final pose must explain
    double min_collinearity_ratio = 0.05;  ///< sqrt(λ2/λ1) of the inliers' spread; below: a line
    double min_planarity_ratio = 0.005;    ///< sqrt(λ3/λ1); below: a plane
};

struct TlsTimings {
    double scale_ms = 0, graph_ms = 0, clique_ms = 0, rotation_ms = 0, translation_ms = 0, total_ms = 0;
};

struct TlsSolution {
    Pose T_dst_src = Pose::Identity();  ///< rotation and translation (scale applied separately)
    double scale = 1.0;
    bool valid = false;
    std::string reason;                 ///< why not valid; empty when valid
    std::vector<int> clique;            ///< indices of the maximum clique of consistent pairs
    bool clique_exact = true;           ///< false if the clique search hit its time budget
    std::vector<int> inliers;           ///< indices the final pose explains within the bound
    TlsTimings timings;
};

/// Correspondences are (src[i], dst[i]) with prior weight weights[i] (empty = all 1).
/// Never throws on bad data: degenerate or hopeless input gives valid = false with a reason.
[[nodiscard]] TlsSolution solve_tls(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                    const std::vector<double>& weights,
                                    const TlsSolverParams& params = {});

/// 1-D truncated least squares by adaptive voting: argmin_x Σ w_i min((x − x_i)²/r_i², c²).
/// Returns x and the indices within their range of it.
struct ScalarTlsResult {
    double value = 0;
    std::vector<int> inliers;
};
[[nodiscard]] ScalarTlsResult tls_scalar(const std::vector<double>& x,
                                         const std::vector<double>& range,
                                         const std::vector<double>& weight, double cbar2 = 1.0);

/// Weighted GNC-TLS rotation: argmin_R Σ w_k min(|b_k − R a_k|² / bound², c²).
[[nodiscard]] Eigen::Matrix3d gnc_tls_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                               const std::vector<double>& weight, double bound,
                                               const TlsSolverParams& params,
                                               std::vector<double>* final_weights = nullptr);

/// Weighted Kabsch: argmin_R Σ w_k |b_k − R a_k|² over SO(3).
[[nodiscard]] Eigen::Matrix3d weighted_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                                const std::vector<double>& weight);

}  // namespace easyreg
