#pragma once
// The local registration family the paper chose from (its "Local Refinement through ICP"):
// point-to-point ICP (SVD) and point-to-plane ICP (linearised, Low 2004); their robust Welsch
// versions with Zhang et al.'s ν schedule ("Fast and Robust ICP", TPAMI 2021: "Robust ICP" and
// "Robust ICP-l"); Anderson acceleration with the energy fallback ("Fast ICP"); and Sparse ICP
// (ℓp, Bouaziz et al. 2013) as a slower accuracy reference. One loop, one correspondence search,
// one quality report; every length in mm, nothing normalised behind the caller's back.
#include <string>
#include <optional>
#include <string_view>
#include <vector>

#include "easyreg/registration/nearest_neighbors.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

enum class IcpMetric { point_to_point, point_to_plane };
enum class IcpLoss {
    l2,         ///< plain least squares
    welsch,     ///< ρ(r) = 1 − exp(−r²/2ν²), ν scheduled (Zhang et al.)
    sparse_lp,  ///< Σ |r|^p, p < 1, by ADMM (Bouaziz et al.); point-to-point only
};

struct IcpParams {
    IcpMetric metric = IcpMetric::point_to_plane;
    IcpLoss loss = IcpLoss::welsch;
    bool anderson = false;            ///< Anderson acceleration over the pose, with energy fallback
    int anderson_window = 5;          ///< m: how many previous iterates are combined
    int max_iterations = 50;          ///< correspondence updates in all
    double max_pair_distance_mm = 20.0;  ///< farther nearest neighbours are not paired
    double max_normal_angle_deg = 180.0; ///< pairs whose normals differ more are dropped (when
                                         ///< both clouds have normals); 180 = off. Trackers use
                                         ///< it against thin anatomy's far side; it makes the
                                         ///< energy check approximate.
    double convergence_mm = 1e-3;     ///< a step moving every source point less than this ends
                                      ///< the run (at the last ν level)
    double level_convergence = 0.01;  ///< a Welsch ν level ends at steps below this × ν
    // Welsch ν: starts at nu_start_factor × the median residual at the initial pose (a larger start lets the
    // partial overlap's unmatched points drag the first level off), halves each
    // time a level converges, down to max(nu_floor_spacing_factor × target spacing, nu_floor_min_mm).
    double nu_start_factor = 1.0;
    double nu_floor_spacing_factor = 0.5;
    double nu_floor_min_mm = 0.5;
    // Sparse ICP: ℓp exponent and the ADMM continuation, given as the residual length below
    // which the ℓp shrinkage treats a pair as an inlier: it starts at sparse_start_threshold_mm
    // and tightens as the penalty μ grows by sparse_mu_growth per ADMM step (with the defaults,
    // to ~0.35 mm after 30 steps), never below sparse_end_threshold_mm. Bouaziz et al. state μ for clouds scaled to a unit box; in mm
    // the thresholds are the honest form of the same schedule.
    double sparse_p = 0.4;
    double sparse_start_threshold_mm = 10.0;
    double sparse_end_threshold_mm = 0.05;
    double sparse_mu_growth = 1.2;
    int sparse_admm_iterations = 30;
    int max_source_points = 0;        ///< 0: all; else an evenly strided subset of the source
    /// Search the pairs on every core (OpenMP). The results are the same either way.
    bool parallel_pairs = true;
    bool skip_back_facing_source = false;  ///< target frame is a camera at its origin: source
                                           ///< points whose normal faces away are not used
    // Quality (not the optimisation): pairs within inlier_distance_mm are inliers. The pose is
    // ill-conditioned when its weakest motion is uncertain by more than max_slide_sd_mm (the
    // RMS displacement of the inliers, one standard deviation): from the residual noise
    // (the RMSE, at least slide_noise_floor_mm), the point count (at most
    // slide_independent_points count as independent) and how little the weakest motion shows
    // in the residual (IcpResult::conditioning).
    double inlier_distance_mm = 3.0;
    double max_slide_sd_mm = 1.0;
    double slide_noise_floor_mm = 0.5;
    int slide_independent_points = 2500;
};

struct IcpResult {
    Pose T_target_source = Pose::Identity();
    bool converged = false;       ///< stopped by the convergence test, not the iteration cap
    int iterations = 0;           ///< correspondence updates used
    double rmse_mm = 0.0;         ///< over inliers, point-to-plane residual (the target's normals,
                                  ///< PCA-estimated when it came without)
    double inlier_fraction = 0.0; ///< of the source points used
    int inliers = 0;
    double time_ms = 0.0;
    /// Of every small motion, the least share of its displacement (mean square over the
    /// inliers) that shows in the point-to-plane residual, in [0, 1]: 0 for a plane, a
    /// cylinder, a sphere. Shape-aware: each rotation is weighed by the inliers' own distance
    /// from its axis (a long bone's roll by its radius, not its length).
    double conditioning = 0.0;
    double slide_sd_mm = 0.0;     ///< the weakest motion's standard deviation (see IcpParams)
    bool ill_conditioned = false; ///< the surface lets the pose slide (a flat or round patch)
    double nu_mm = 0.0;           ///< final Welsch ν (0 for other losses)
    int anderson_rejected = 0;    ///< accelerated steps the energy check refused
};

/// A static target: its points, normals (estimated by PCA when the cloud has none) and the
/// nearest-neighbour tree, built once and reused for every alignment against it.
class IcpTarget {
public:
    explicit IcpTarget(PointCloud target, int normal_neighbors = 10);
    [[nodiscard]] const PointCloud& cloud() const { return cloud_; }
    [[nodiscard]] const NearestNeighbors& neighbors() const { return tree_; }
    [[nodiscard]] double spacing_mm() const { return spacing_mm_; }  ///< median NN distance
    [[nodiscard]] bool normals_oriented() const { return normals_oriented_; }
    /// For a target aligned against many times (the tracked model): nearest-neighbour lookups
    /// through a surface grid of `cell_factor` × spacing cells within `band_mm` of the surface
    /// (NearestNeighbors::build_surface_grid); the same nearest points, 1.5–2× faster.
    void build_surface_grid(double band_mm = 10.0, double cell_factor = 1.0);

private:
    PointCloud cloud_;
    NearestNeighbors tree_;
    double spacing_mm_ = 0.0;
    bool normals_oriented_ = true;
};

/// Aligns `source` to the target: returns T_target_source (source points into the target frame).
[[nodiscard]] IcpResult icp(const IcpTarget& target, const PointCloud& source,
                            const Pose& T_target_source_init, const IcpParams& params = {});

// The named methods of the benchmark and their parameters.
enum class IcpMethod {
    point_to_point,         ///< ICP (Besl & McKay), SVD step
    point_to_plane,         ///< ICP-l (Low 2004)
    robust_point_to_point,  ///< "Robust ICP": Welsch, Anderson-accelerated
    robust_point_to_plane,  ///< "Robust ICP-l": Welsch point-to-plane (our registration refinement)
    fast_icp,               ///< "Fast ICP": point-to-point, Anderson-accelerated
    fast_point_to_plane,    ///< point-to-plane, Anderson-accelerated
    sparse_icp,             ///< Sparse ICP, ℓ0.4 point-to-point
};
[[nodiscard]] std::vector<IcpMethod> all_icp_methods();
[[nodiscard]] std::string method_name(IcpMethod method);  ///< e.g. "robust_point_to_plane"
/// The method `method_name` calls `name`; nullopt for a name it does not know.
[[nodiscard]] std::optional<IcpMethod> icp_method_named(std::string_view name);
[[nodiscard]] IcpParams params_for(IcpMethod method);

/// Frame-to-frame tracking settings for a method, from the previous frame's pose: pairs within
/// 10 mm (the anatomy moves at most a few mm between 45 Hz frames), normals within 60 deg (the
/// camera-facing scene never pairs with the far side of thin bone), 30 iterations, steps
/// below 0.01 mm end it, and at most 2,500 scene points (an even stride) take part, on one
/// thread (a tracking frame must not wait for a second core that something else holds).
[[nodiscard]] IcpParams tracking_params(IcpMethod method);

/// Refinement after global registration, on the model's structure: robust point-to-plane
/// (`params_for(robust_point_to_plane)`) stopping at steps below 0.01 mm, a fiftieth of the
/// AHAT noise's effect on the pose, instead of 0.001 mm.
[[nodiscard]] IcpParams refinement_params();

/// The tracking/refinement form: the model's tree is built once (`model`), the scene points
/// (camera frame) are brought into the model frame, so nothing is built per frame.
struct RefineResult {
    Pose T_camera_model = Pose::Identity();
    bool converged = false;
    int iterations = 0;
    double rmse_mm = 0.0;
    double inlier_fraction = 0.0;  ///< of the scene points used that land on the model
    double time_ms = 0.0;
    bool ill_conditioned = false;
    double conditioning = 0.0;
    double slide_sd_mm = 0.0;
};
[[nodiscard]] RefineResult refine(const IcpTarget& model, const PointCloud& scene_camera,
                                  const Pose& T_camera_model_init, const IcpParams& params);

}  // namespace easyreg
