#pragma once
// The session pipeline behind `serve` and `replay` (one code path): per frame, SEARCHING runs
// depth correction, the region crop, global registration, robust refinement and the quality
// gate; TRACKING runs ICP from the paper's initialisation rule with head-motion compensation
// and the model-box crop, then the gate; failures report LOST at once and re-register after a
// few frames. Deterministic: the same frames and events give the same poses. No I/O.
#include <memory>
#include <optional>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/registration/correction_plausibility.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/registration/global_registration.hpp"
#include "easyreg/registration/icp.hpp"
#include "easyreg/registration/silhouette_support.hpp"
#include "easyreg/registration/surface_bias.hpp"
#include "easyreg/core/roi.hpp"
#include "easyreg/tracking/tracking_state.hpp"

namespace easyreg {

/// What a tracked pose must satisfy to be reported as TRACKING.
struct QualityGateParams {
    int min_scene_points = 150;        ///< in the predicted model box (at the tracking stride)
    double max_rmse_mm = 2.5;          ///< point-to-plane RMSE of the inliers
    /// Of the box's scene points, the share that lands on the model. Low on purpose: the box
    /// also holds the table the anatomy lies on; occlusion is low_support's job.
    double min_inlier_fraction = 0.3;
    /// A pose under min_inlier_fraction still passes when this share of the scene points inside
    /// the model's silhouette lands on it (silhouette_support.hpp): a long bone lying on the
    /// table fills little of its own axis-aligned box, so its right poses score near 0.3 on
    /// the box (the tibia never registered from 800 mm) but well above this on the silhouette,
    /// while a spine slid along itself by a vertebra or two stays below it.
    double min_silhouette_fraction = 0.66;
    /// Inliers (scene points on the model) relative to the registration frame's: a hand over
    /// the anatomy keeps the fraction high on what is left but this count falls.
    double min_support_ratio = 0.3;
    bool reject_ill_conditioned = true;  ///< a pose free to slide along the surface
    /// Largest plausible motion of the model centre between accepted frames, plus a slack for
    /// noise: anatomy on a table moves far slower; a larger step is a slide, not motion.
    double max_speed_mm_s = 400.0;
    double max_rotation_rate_deg_s = 180.0;
    double jump_slack_mm = 3.0;
    double jump_slack_deg = 3.0;
};

/// The registration the session runs: the defaults, whose clique search ends on a node budget
/// (ahat_solver()), so replay gives the served poses.
inline GlobalRegistrationParams deterministic_global_params() { return GlobalRegistrationParams{}; }

struct PipelineParams {
    int registration_pixel_stride = 1;  ///< registration scene: every pixel of the region
    int tracking_pixel_stride = 2;      ///< tracking: every 2nd pixel (frame → cloud 1.8 vs 19 ms)
    /// A track whose model box spans fewer pixels than this where it was registered (a small
    /// or distant anatomy) reads every pixel, its normals still from tracking_pixel_stride
    /// apart; 0: never. Kept until the next registration, so the support the gate compares
    /// is counted on one grid.
    int fine_tracking_window_px = 12000;
    double box_margin_mm = 5.0;         ///< the paper's AABB filter grown by this much
    IcpMethod tracking_method = IcpMethod::robust_point_to_plane;  ///< best tracking score (docs/icp.md)
    int lost_after_failures = 3;  ///< consecutive failed frames before global re-registration
    QualityGateParams gate;
    /// Global registration as docs/registration.md, except that the clique search is bounded
    /// by nodes (the same result whatever the load, so replay reproduces serve) with a 50 ms
    /// wall-clock safety net.
    GlobalRegistrationParams global = deterministic_global_params();
    double max_registration_rmse_mm = 2.0;  ///< the refined registration must fit this well
    /// Only a registration a second, independent attempt found again (GlobalResult::confirmed)
    /// is tracked; else the next frame registers again (registration_memory_s). Unconfirmed
    /// poses were the only wrong ones: the head skin seen from 800 mm registered a ~175-degree
    /// flip (44 mm off) on 10 of 90 frames, every one unconfirmed, at overlaps (0.77-0.80) a
    /// validation threshold cannot tell from right ones (docs/benchmarks.md, "Every anatomy").
    bool require_confirmed_registration = true;
    /// Poses that validated on registration frames up to this long ago (seconds) stand as
    /// earlier poses in the next registration (GlobalRegistration::register_scene): a frame's
    /// attempt that finds one again confirms it, one clearly better keeps a worse pose from
    /// being confirmed. Carried in the world frame when frames have rig poses; 0: every frame
    /// on its own.
    double registration_memory_s = 1.0;
    double velocity_smoothing = 0.5;        ///< weight of the newest finite difference
    /// Frames further apart than this start tracking from the constant-velocity prediction;
    /// closer ones (a 45 Hz stream) from the last pose, the paper's rule, where prediction
    /// doubled errors along weakly constrained directions (docs/tracking.md).
    double predict_after_s = 0.05;
    DepthCorrectionParams correction;       ///< fitting TOOL_POINTS against a frame
    /// The fitted correction's region: the sphere around the tool points grown by this much.
    double correction_region_margin_mm = 20.0;
    /// A fitted correction beyond these is refused (implausible_correction) and the previous kept.
    CorrectionLimits correction_limits;
    /// Also take off what the correction left at each tool point, mapped onto the model's
    /// surface at the first pose accepted after the fit (surface_bias.hpp): the bias varying
    /// across the skin and the table's multipath, where the tool traced.
    bool correction_surface_map = true;
    /// The map from every pixel of the fit's frame against the model placed on the tool points
    /// (the pose they alone give, from the first accepted pose), not only from the tool points'
    /// own residuals; those are the fallback when the tool points do not hold the model.
    bool correction_surface_map_from_frame = true;
    SurfaceBiasParams surface_bias;
};

/// The model's velocity for display interpolation: `in_world` when both frames had rig poses.
struct ModelVelocity {
    Vec3 linear_mm_s = Vec3::Zero();      ///< of the pose's translation
    Vec3 angular_deg_s = Vec3::Zero();    ///< rotation-vector rate, reference-frame axes
    bool in_world = false;
};

/// The pipeline's answer for one frame (the POSE message's content).
struct FrameResult {
    std::uint64_t frame_sequence = 0;
    std::int64_t host_ticks = 0;
    TrackingState state = TrackingState::searching;
    PoseReason reason = PoseReason::none;
    bool pose_valid = false;  ///< T_camera_model is this frame's pose (state TRACKING)
    Pose T_camera_model = Pose::Identity();
    std::optional<Pose> T_world_model;  ///< when the frame had T_world_rig
    double rmse_mm = 0, inlier_fraction = 0;
    std::size_t scene_points = 0;
    std::optional<ModelVelocity> velocity;
    bool registered = false;       ///< global registration ran on this frame
    /// The session's last TOOL_POINTS fitted an implausible correction, which was refused: the
    /// pose rests on the depth without it (POSE flag, STATUS correction_refused).
    bool correction_refused = false;
    double registration_ms = 0;    ///< its time, when it ran
    double processing_ms = 0;      ///< the whole frame
    /// The pose the gate refused on this frame (a registration candidate or a tracking step),
    /// for pictures of why it was refused; never a pose to use (T_camera_model is identity).
    std::optional<Pose> refused_T_camera_model;
};

/// Counts over the session, for status lines and reports.
struct PipelineCounters {
    std::uint64_t frames = 0, tracked = 0, lost = 0, registrations = 0, registrations_failed = 0,
                  recoveries = 0;
};

class TrackingPipeline {
public:
    /// `model`: the prepared model cloud (mm, outward normals). Builds the model's features and
    /// nearest-neighbour structures once (about a second).
    TrackingPipeline(const PointCloud& model, std::shared_ptr<const CameraModel> camera,
                     PipelineParams params = {});
    ~TrackingPipeline();

    /// The camera the frames come from (a headset may send its own table).
    void set_camera(std::shared_ptr<const CameraModel> camera);
    [[nodiscard]] const CameraModel& camera() const { return *camera_; }
    [[nodiscard]] std::shared_ptr<const CameraModel> camera_ptr() const { return camera_; }
    void set_T_rig_camera(const Pose& T_rig_camera) { T_rig_camera_ = T_rig_camera; }
    [[nodiscard]] const Pose& T_rig_camera() const { return T_rig_camera_; }
    /// The user's region; a world-frame region is carried into each frame's camera frame
    /// with its rig pose (frames without one use it as if camera-frame).
    void set_region(const Region& region, RegionFrame frame);
    /// A correction from elsewhere (a file): no tool points, so no surface map.
    void set_correction(std::optional<DepthCorrection> correction) {
        correction_ = std::move(correction);
        correction_region_model_.reset();
        surface_bias_ = {};
        pending_residuals_.reset();
    }
    /// The correction as set or fitted: its region in the camera frame of the frame it was
    /// fitted on. Where it applies to a later frame: correction_at.
    [[nodiscard]] const std::optional<DepthCorrection>& correction() const { return correction_; }
    /// The correction with its region where it applies with the model at `T_camera_model`
    /// (nullopt: not known yet). Once a pose has placed the model after the
    /// correction was set, the region moves with the anatomy: the tool traced the anatomy's
    /// surface, and a region left where it was fitted corrects an anatomy sliding out of it on
    /// one side only (docs/tracking.md). Before that, it stays where it was fitted. With no
    /// pose, the last accepted one places it.
    [[nodiscard]] std::optional<DepthCorrection> correction_at(const std::optional<Pose>& T_camera_model) const;
    /// Why the last fitted correction was refused; nullopt when it was adopted (or none was fitted).
    [[nodiscard]] const std::optional<std::string>& correction_refused() const { return correction_refused_; }
    [[nodiscard]] const Region& region() const { return region_; }
    [[nodiscard]] RegionFrame region_frame() const { return region_frame_; }
    /// Fits the region-specific depth correction from tool-traced points against `frame`'s
    /// raw surface and adopts it. The region is the sphere around the points grown by
    /// `correction_region_margin_mm`. Throws std::invalid_argument when it cannot (world-frame points and
    /// no rig pose, too few paired points).
    DepthCorrectionFit fit_correction(const Frame& frame, const std::vector<Vec3>& tool_points, RegionFrame points_frame);

    void reset();                 ///< back to SEARCHING, forgetting every pose (and unpaused)
    void request_registration();  ///< register again on the next frame, even while tracking
    void set_paused(bool paused) { paused_ = paused; }

    [[nodiscard]] FrameResult process(const Frame& frame);
    [[nodiscard]] TrackingState state() const { return state_; }
    [[nodiscard]] const PipelineCounters& counters() const { return counters_; }
    [[nodiscard]] const PointCloud& model() const;
    [[nodiscard]] const Aabb& model_box() const { return model_box_; }

private:
    struct Accepted {
        Pose T_camera_model;
        std::optional<Pose> T_world_camera;
        std::int64_t host_ticks;
    };
    [[nodiscard]] Pose T_camera_region(const Frame& frame) const;
    /// The frame's points in the user's region (camera frame, mm, no normals), not yet
    /// corrected: see corrected().
    [[nodiscard]] PointCloud region_cloud(const Frame& frame, int stride) const;
    /// The pixels that can see the model's box at `T_camera_model` on a grid of `stride`
    /// (nullopt: the whole frame, part of the box is outside the image).
    [[nodiscard]] std::optional<PixelWindow> tracking_window(const Pose& T_camera_model, int stride) const;
    /// The stride a track registered at `T_camera_model` reads (fine_tracking_window_px).
    [[nodiscard]] int tracking_stride_at(const Pose& T_camera_model) const;
    /// `cloud` with the depth correction applied as it stands at `T_camera_model` (correction_at).
    [[nodiscard]] PointCloud corrected(PointCloud cloud, const std::optional<Pose>& T_camera_model) const;
    /// The tracking scene: only the pixels that can see the model's box at `T_camera_model`.
    [[nodiscard]] PointCloud tracking_scene_near(const Frame& frame, const Pose& T_camera_model) const;
    /// The scene with the correction's incidence term taken off against the model at a pose.
    [[nodiscard]] PointCloud without_incidence_bias(PointCloud scene_camera, const Pose& T_camera_model) const;
    void search(const Frame& frame, FrameResult& out);
    /// How a track step is judged: a normal frame; the handover from registration (no support
    /// to compare with yet, no time allowance); re-acquiring after a loss (no time allowance:
    /// the local retry may only find the anatomy where it was hidden, else re-register).
    enum class StepKind { normal, handover, reacquire };
    void track(const Frame& frame, FrameResult& out, StepKind kind = StepKind::normal);
    /// ICP from `start` onto the box-cropped scene; fills `out` and says whether the gate passed.
    bool track_from(const PointCloud& scene, const Pose& start, const Frame& frame, FrameResult& out,
                    StepKind kind = StepKind::normal);
    [[nodiscard]] std::optional<Pose> predicted_start(const Frame& frame) const;
    /// The inlier gate: the box's share, or else the silhouette's (QualityGateParams). `scene`
    /// is what the camera sees around the model before the box crop.
    [[nodiscard]] bool explains_enough(double box_fraction, const PointCloud& scene, const Pose& T_camera_model) const;
    void accept(const Frame& frame, FrameResult& out);
    void map_residuals_onto_model(const Frame& frame, const Pose& T_camera_model);
    [[nodiscard]] std::optional<Pose> T_world_camera(const Frame& frame) const;

    PipelineParams params_;
    std::shared_ptr<const CameraModel> camera_;
    std::unique_ptr<IcpTarget> model_target_;
    std::unique_ptr<GlobalRegistration> global_;
    Aabb model_box_;
    Pose T_rig_camera_ = Pose::Identity();
    Region region_;
    RegionFrame region_frame_ = RegionFrame::camera;
    std::optional<DepthCorrection> correction_;
    /// correction_'s region on the model, once a pose has placed the model since it was set.
    std::optional<Region> correction_region_model_;
    std::optional<Pose> last_accepted_pose_;  ///< T_camera_model of the last accepted frame
    std::optional<std::string> correction_refused_;
    /// The last fit's residuals and what the frame-wide map needs, waiting for a pose to place
    /// them on the model; then the map, one value per model point.
    struct PendingResiduals {
        std::vector<Vec3> at;  ///< the fit frame's camera frame, as every field here
        std::vector<double> mm;
        std::optional<Pose> T_world_camera_fit;  ///< the fit frame's head pose, when it had one
        /// The fit frame's points in the user's region, every pixel, the correction applied, and
        /// the tool points: the model placed on the tool points says every pixel's error.
        PointCloud fit_scene_camera;
        std::vector<Vec3> tool_camera;
    };
    /// Whether a step of `step` in `dt_s` is within the gate's speed and rotation rate (+ slack).
    [[nodiscard]] bool within_gate_rates(const PoseError& step, double dt_s) const;
    /// Whether the anatomy could have moved from its last accepted pose to `T_camera_model`
    /// (at `frame`) within the gate's speed and rotation rate; true when it was never seen.
    [[nodiscard]] bool reachable_since_last_seen(const Frame& frame, const Pose& T_camera_model) const;
    /// The model placed on the pending fit's tool points (the fit frame's T_camera_model), from
    /// `start` in that frame; nullopt when they do not hold it (too few on it, a slide).
    [[nodiscard]] std::optional<Pose> pose_on_tool_points(const Pose& start) const;
    std::optional<PendingResiduals> pending_residuals_;
    SurfaceBiasMap surface_bias_;

    TrackingState state_ = TrackingState::searching;
    bool paused_ = false;
    bool register_requested_ = false;
    std::optional<Accepted> last_success_;
    std::optional<Pose> registration_pose_;
    /// Valid poses of the registration frames since the last track (registration_memory_s).
    struct EarlierPose {
        Pose T_reference_model;  ///< T_world_model when in_world, else T_camera_model
        bool in_world = false;
        std::int64_t found_ticks = 0;  ///< the frame an attempt first found it on
    };
    std::vector<EarlierPose> earlier_poses_;
    /// Drops the stale earlier_poses_ and returns the rest in `frame`'s camera frame, in order.
    [[nodiscard]] std::vector<Pose> earlier_poses_at(const Frame& frame);
    /// Replaces earlier_poses_ with `g`'s best valid poses (GlobalResult::valid_poses index
    /// the poses earlier_poses_at returned).
    void remember_valid_poses(const Frame& frame, const GlobalResult& g);
    double registration_support_ = 0.0;  ///< inliers of the registration frame
    int tracking_stride_ = 2;            ///< this track's pixel stride, chosen at its registration
    int failures_ = 0;
    std::optional<ModelVelocity> velocity_;
    PipelineCounters counters_;
};

}  // namespace easyreg
