#pragma once
// Global registration: find the model in a camera-frame scene cloud from any starting
// orientation, with no initial guess, and know when that failed. Model features are computed
// once, when the registration object is built; each scene costs one feature pass, matching
// and the TLS solver.
#include <memory>
#include <string>
#include <vector>

#include "easyreg/registration/features.hpp"
#include "easyreg/registration/icp.hpp"
#include "easyreg/registration/tls_solver.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

struct MatchingParams {
    double max_descriptor_distance = 1e9;  ///< τ: FPFH L2 distance above which no match
    double ratio = 1.0;                    ///< Lowe ratio d1/d2 (1 = off)
    bool mutual = false;                   ///< keep only mutual nearest neighbours
    int top_k = 3;                         ///< model matches per scene keypoint
    int max_correspondences = 1200;        ///< keep the best by weight
    /// Every `narrow_every`-th attempt (the 2nd, 4th, …; 0: none) keeps only this many of the
    /// best: the weaker matches raise the head skin's confirmations but form a wrong clique on
    /// some views, where the narrow attempts still find the right one.
    int narrow_correspondences = 600;
    int narrow_every = 2;
    float search_epsilon = 0.5f;           ///< approximate descriptor search (0 = exact)
};

struct SceneFilterParams {
    /// Remove the dominant plane (the operating table under the drape) when it holds at least
    /// `plane_min_share` of the region's points: flat clutter only produces false matches.
    bool remove_dominant_plane = true;
    double plane_threshold_mm = 4.0;
    double plane_min_share = 0.2;
};

struct ValidationParams {
    double surface_distance_mm = 4.0;  ///< a model point "lands on the scene" within this
    double min_overlap = 0.7;          ///< share of visible model points that must land
    int min_facing_points = 30;
    /// Two unconfirmed valid poses that disagree: the better must beat the other by this much
    /// overlap, or the result is ambiguous (not valid).
    double ambiguity_margin = 0.05;
};

/// Feature scales for anatomy seen by AHAT at 300-700 mm (1-2 mm depth noise): coarser than
/// the noise so normals and FPFH are stable.
inline FeatureParams ahat_features() {
    FeatureParams p;
    p.voxel_mm = 4.0;
    p.normal_radius_mm = 10.0;
    p.fpfh_radius_mm = 25.0;
    return p;
}

/// ε for FPFH correspondences: a keypoint's partner is up to about a voxel away, plus AHAT noise.
/// The clique search ends on a node budget, not on the clock, so the answer does not depend on
/// what else the machine is doing (replay gives the served poses); the time budget only guards.
inline TlsSolverParams ahat_solver() {
    TlsSolverParams p;
    p.noise_bound_mm = 6.0;
    p.clique_node_budget = 5000;
    p.clique_time_budget_ms = 50.0;
    return p;
}

/// The model side's keypoints: curvature-aware like the scene's, but by default all N of the
/// N thinned points are drawn (no spacing), so the true partner of a scene keypoint is always
/// within a voxel. Set max_keypoints / keypoint_spacing_mm to sample the model sparser.
inline FeatureParams ahat_model_features() {
    FeatureParams p = ahat_features();
    p.keypoint_spacing_mm = 0.0;
    p.max_keypoints = 1 << 30;
    return p;
}

/// The polish after the TLS solver: robust point-to-plane ICP (Welsch) of the camera-facing
/// model points onto the thinned scene, 25 iterations, ν floor 0.8 mm (a fifth of the
/// scene's 4 mm voxel spacing), no normal test (the scene normals are PCA on a 4 mm grid).
inline IcpParams polish_icp_params() {
    IcpParams p = params_for(IcpMethod::robust_point_to_plane);
    p.max_iterations = 25;
    p.nu_floor_spacing_factor = 0.0;
    p.nu_floor_min_mm = 0.8;
    p.convergence_mm = 0.01;
    p.max_normal_angle_deg = 180.0;
    p.skip_back_facing_source = true;
    p.inlier_distance_mm = 2.4;  // 3 ν at the floor
    return p;
}

struct GlobalRegistrationParams {
    /// Model features (computed once): keypoints drawn as ahat_model_features() says, each
    /// described as seen from `model_views` directions, because a partial view's FPFH only
    /// sees the near side of thin anatomy (a vertebra's processes) while the whole model's
    /// would mix both sides.
    FeatureParams model_features = ahat_model_features();
    int model_views = 20;
    FeatureParams scene_features = ahat_features();
    /// The scene's normal radius grows with its range: AHAT's depth noise grows with range
    /// while a radius of the same mm holds fewer pixels, so from 800 mm normals (and the
    /// curvature the keypoints are drawn by) at 10 mm are mostly noise. scene_features'
    /// radius up to `near_range_mm` (the scene's median range), `far_normal_radius_mm` from
    /// `far_range_mm` on, linear between; the model's stays (docs/registration.md).
    double near_range_mm = 600.0;
    double far_range_mm = 800.0;
    double far_normal_radius_mm = 14.0;
    SceneFilterParams scene_filter;
    MatchingParams matching;
    TlsSolverParams solver = ahat_solver();
    bool refine = true;                ///< polish the TLS pose with robust point-to-plane ICP
    IcpParams refinement = polish_icp_params();
    int refinement_points = 1000;      ///< model points the polish uses (evenly strided)
    /// Scene keypoints and descriptors are computed once, `keypoint_pools` × max_keypoints of
    /// them; each attempt matches a different random subset of max_keypoints (at most 3/4 of
    /// them). A valid pose must be confirmed by a second attempt, or an earlier frame's pose,
    /// finding it again (within `agreement_mm` and `agreement_deg`) while no other valid pose
    /// explains the scene clearly better (by `validation.ambiguity_margin`); up to `max_attempts`.
    int keypoint_pools = 2;
    /// Two valid poses this close are one answer, the one with the better overlap: a second
    /// find this close confirms it, and they never make a scene ambiguous. From 800 mm a polish
    /// leaves the head's dome 5-15 deg from where another attempt's settled, while its wrong
    /// poses lie 40 deg and 180 deg away (docs/registration.md).
    double agreement_mm = 10.0;
    double agreement_deg = 15.0;
    /// Try the pose turned 180 deg about each principal axis of the visible model: adopt a
    /// clearly better one, flag the result ambiguous when one is about as good.
    bool check_symmetry = true;
    int symmetry_polish_iterations = 25;  ///< the polish that scores each flipped pose
    int max_attempts = 8;
    bool require_confirmation = true;
    ValidationParams validation;
};

struct StageTimings {
    double filter_ms = 0, normals_ms = 0, descriptors_ms = 0, matching_ms = 0, clique_ms = 0,
           rotation_ms = 0, translation_ms = 0, refinement_ms = 0, validation_ms = 0, symmetry_ms = 0,
           total_ms = 0;
};

/// A pose that validated on a scene, and where it came from.
struct ValidPose {
    Pose T_camera_model = Pose::Identity();
    double overlap = 0.0;
    int earlier = -1;  ///< index into the earlier poses it was polished from, or -1: an attempt's
};

struct GlobalResult {
    Pose T_camera_model = Pose::Identity();         ///< refined when refinement is on
    Pose T_camera_model_coarse = Pose::Identity();  ///< the TLS solver's pose
    double scale = 1.0;
    bool valid = false;
    std::string reason;             ///< why not valid
    int attempts = 0;
    bool confirmed = false;         ///< a second, independent find agreed (agreement_mm/deg)
    double symmetric_overlap = 0.0; ///< best overlap of the 180-degree symmetric alternatives
    int correspondences = 0;
    int clique_size = 0;
    int inliers = 0;
    double overlap = 0.0;           ///< share of camera-facing model points on the scene
    double rmse_mm = 0.0;           ///< point-to-plane RMSE of the refinement's inliers
    std::vector<std::pair<int, int>> inlier_pairs;  ///< (model keypoint, scene keypoint) indices
    /// Every distinct pose that validated on this scene (the attempts' and the earlier poses'
    /// that still explain it), polished on it: what a caller carries to the next frame.
    std::vector<ValidPose> valid_poses;
    StageTimings timings;
};

/// Putative correspondences: scene keypoint → nearest model descriptors, with weights
/// w = similarity · curvature importance (docs/registration.md).
struct Correspondences {
    std::vector<Vec3> model, scene;
    std::vector<double> weight;
    std::vector<std::pair<int, int>> keypoints;  ///< (model keypoint, scene keypoint)
};

class GlobalRegistration {
public:
    /// `model`: the prepared model (mm, outward normals), model frame.
    GlobalRegistration(const PointCloud& model, GlobalRegistrationParams params = {});
    ~GlobalRegistration();
    GlobalRegistration(GlobalRegistration&&) noexcept;
    GlobalRegistration& operator=(GlobalRegistration&&) noexcept;

    /// `scene`: camera-frame points (mm), already cropped to the region of interest.
    /// `earlier_T_camera_model`: poses that validated on earlier frames, in this scene's camera
    /// frame. Each that still explains this scene, once polished on it, stands as a valid pose
    /// found before the attempts: an attempt that finds it again (within the agreement)
    /// confirms it, as does a second earlier pose that lands on it, and a pose that explains
    /// the scene clearly better keeps a worse one from being confirmed. Used only with
    /// `require_confirmation` (without it the first valid attempt is the answer).
    [[nodiscard]] GlobalResult register_scene(const PointCloud& scene,
                                              const std::vector<Pose>& earlier_T_camera_model = {}) const;

    [[nodiscard]] const FeatureCloud& model_features() const;
    /// The scene's features exactly as register_scene computes them (plane removal, thinning,
    /// normals, all pooled keypoints, FPFH): for baselines that must use the same features.
    [[nodiscard]] FeatureCloud describe_scene(const PointCloud& scene, StageTimings* timings = nullptr) const;
    [[nodiscard]] const GlobalRegistrationParams& params() const { return params_; }
    /// The normal radius describe_scene uses for this camera-frame scene (near/far_range_mm).
    [[nodiscard]] double scene_normal_radius_mm(const PointCloud& scene_camera) const;
    /// Matching alone (for baselines that use the same features, and for tests).
    [[nodiscard]] Correspondences match(const FeatureCloud& scene) const;

private:
    struct SceneContext;
    struct Knn;
    struct KnnSearch;
    [[nodiscard]] int knn_count() const;
    /// Matching of the scene keypoints `subset` (indices into scene.keypoints), whose nearest
    /// model descriptors `knn` holds in the same order.
    [[nodiscard]] Correspondences match_with(const FeatureCloud& scene, const std::vector<std::size_t>& subset,
                                             const std::vector<const Knn*>& knn, int cap) const;
    /// The pooled keypoints (indices into the scene's) attempt `attempt_index` matches.
    [[nodiscard]] std::vector<std::size_t> attempt_keypoints(const SceneContext& scene, int attempt_index) const;
    /// `knn_ms`: the descriptor searches done for this attempt before it ran (its matching time).
    [[nodiscard]] GlobalResult attempt(const SceneContext& scene, int attempt_index, double knn_ms) const;
    /// The polish from `r.T_camera_model_coarse` (when `refine`) and the overlap with the scene.
    void polish_and_score(const SceneContext& scene, GlobalResult& r) const;
    /// An earlier frame's pose polished and validated on this scene, as an attempt would be.
    [[nodiscard]] GlobalResult revalidate(const SceneContext& scene, const Pose& T_camera_model) const;
    /// Searches the descriptors of attempts [first, last) that no earlier attempt searched;
    /// returns the time per attempt.
    double search_descriptors(SceneContext& scene, int first, int last) const;
    [[nodiscard]] IcpResult polish(const SceneContext& scene, const Pose& T_camera_model,
                                   const IcpParams& icp_params) const;
    void check_symmetric_poses(const SceneContext& scene, GlobalResult& result) const;
    struct Impl;
    GlobalRegistrationParams params_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg
