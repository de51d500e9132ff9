#include "easyreg/tracking/pipeline.hpp"
#include "easyreg/registration/incidence_correction.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/core/model_box_crop.hpp"
#include "easyreg/core/ticks.hpp"

namespace easyreg {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}


Vec3 rotation_vector_deg(const Eigen::Matrix3d& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.axis() * aa.angle() * 180.0 / M_PI;
}

}  // namespace

const char* state_name(TrackingState state) {
    switch (state) {
        case TrackingState::searching: return "SEARCHING";
        case TrackingState::tracking: return "TRACKING";
        case TrackingState::lost: return "LOST";
    }
    return "?";
}

const char* reason_name(PoseReason reason) {
    switch (reason) {
        case PoseReason::none: return "none";
        case PoseReason::registering: return "registering";
        case PoseReason::registration_failed: return "registration_failed";
        case PoseReason::too_few_points: return "too_few_points";
        case PoseReason::high_rmse: return "high_rmse";
        case PoseReason::few_inliers: return "few_inliers";
        case PoseReason::ill_conditioned: return "ill_conditioned";
        case PoseReason::low_support: return "low_support";
        case PoseReason::pose_jump: return "pose_jump";
        case PoseReason::paused: return "paused";
        case PoseReason::no_camera: return "no_camera";
    }
    return "unknown";
}

TrackingPipeline::TrackingPipeline(const PointCloud& model, std::shared_ptr<const CameraModel> camera,
                                   PipelineParams params)
    : params_(std::move(params)), camera_(std::move(camera)) {
    if (!camera_) throw std::invalid_argument("TrackingPipeline: no camera model");
    if (model.size() < 100 || !model.has_normals())
        throw std::invalid_argument("TrackingPipeline: the model needs at least 100 points with normals");
    model_target_ = std::make_unique<IcpTarget>(model);
    model_target_->build_surface_grid();
    global_ = std::make_unique<GlobalRegistration>(model, params_.global);
    model_box_ = bounding_box(model.points);
    tracking_stride_ = params_.tracking_pixel_stride;
}

TrackingPipeline::~TrackingPipeline() = default;

const PointCloud& TrackingPipeline::model() const { return model_target_->cloud(); }

void TrackingPipeline::set_camera(std::shared_ptr<const CameraModel> camera) {
    if (!camera) throw std::invalid_argument("TrackingPipeline: no camera model");
    camera_ = std::move(camera);
}

void TrackingPipeline::set_region(const Region& region, RegionFrame frame) {
    region_ = region;
    region_frame_ = frame;
    earlier_poses_.clear();  // they validated on another region's scene
}

void TrackingPipeline::reset() {
    state_ = TrackingState::searching;
    last_success_.reset();
    last_accepted_pose_.reset();
    registration_pose_.reset();
    earlier_poses_.clear();
    velocity_.reset();
    failures_ = 0;
    register_requested_ = false;
    paused_ = false;
}

void TrackingPipeline::request_registration() { register_requested_ = true; }

std::optional<Pose> TrackingPipeline::T_world_camera(const Frame& frame) const {
    if (!frame.T_world_rig) return std::nullopt;
    return *frame.T_world_rig * T_rig_camera_;
}

Pose TrackingPipeline::T_camera_region(const Frame& frame) const {
    if (region_frame_ == RegionFrame::world)
        if (auto T_wc = T_world_camera(frame)) return T_wc->inverse();
    return Pose::Identity();
}

std::optional<DepthCorrection> TrackingPipeline::correction_at(const std::optional<Pose>& T_camera_model) const {
    if (!correction_) return std::nullopt;
    DepthCorrection c = *correction_;
    const std::optional<Pose>& placed = T_camera_model ? T_camera_model : last_accepted_pose_;
    if (correction_region_model_ && placed) c.region = transform_region(*correction_region_model_, *placed);
    return c;
}

PointCloud TrackingPipeline::corrected(PointCloud cloud, const std::optional<Pose>& T_camera_model) const {
    if (const auto c = correction_at(T_camera_model)) return apply_depth_correction(*c, cloud);
    return cloud;
}

std::optional<PixelWindow> TrackingPipeline::tracking_window(const Pose& T_camera_model, int stride) const {
    // The box filter would drop every other pixel's point anyway; reading only these halves
    // the frame's cost (most of it is memory traffic through the unit-ray table). A pixel of
    // stride padding: the window's edge rounds outwards onto the stride grid.
    const auto c = correction_at(T_camera_model);
    return model_box_pixel_window(*camera_, model_box_, T_camera_model, params_.box_margin_mm, c ? &*c : nullptr,
                                  stride + 1);
}

int TrackingPipeline::tracking_stride_at(const Pose& T_camera_model) const {
    // A few hundred points on a vertebra or a distant view: their noise, not the sensor's
    // bias, sets the pose (docs/tracking.md).
    const auto w = tracking_window(T_camera_model, params_.tracking_pixel_stride);
    if (!w) return params_.tracking_pixel_stride;
    const long pixels = static_cast<long>(std::max(0, w->u1 - w->u0)) * std::max(0, w->v1 - w->v0);
    return pixels < params_.fine_tracking_window_px ? 1 : params_.tracking_pixel_stride;
}

PointCloud TrackingPipeline::tracking_scene_near(const Frame& frame, const Pose& T_camera_model) const {
    FrameCloudParams fp;
    fp.window = tracking_window(T_camera_model, tracking_stride_);
    fp.pixel_stride = tracking_stride_;
    // Grid normals: the normal test keeps the near surface from pairing with the far side.
    // Normals one pixel apart are noisier than the stride-2 grid's, and at 5 fps they let
    // wrong frames through the gate (docs/tracking.md).
    fp.normal_step_px = std::max(tracking_stride_, params_.tracking_pixel_stride);
    fp.compute_normals = true;
    return corrected(frame_to_cloud(frame, *camera_, fp).cloud, T_camera_model);
}

PointCloud TrackingPipeline::region_cloud(const Frame& frame, int stride) const {
    // No normals: global registration estimates its own on a 4 mm grid (tracking's come from
    // the pixel grid, tracking_scene_near).
    FrameCloudParams fp;
    fp.pixel_stride = stride;
    fp.region = transform_region(region_, T_camera_region(frame));
    return frame_to_cloud(frame, *camera_, fp).cloud;
}

PointCloud TrackingPipeline::without_incidence_bias(PointCloud scene, const Pose& T_camera_model) const {
    const auto c = correction_at(T_camera_model);
    if (!c) return scene;
    return remove_incidence_bias(*model_target_, std::move(scene), T_camera_model, *c,
                                 surface_bias_.empty() ? nullptr : &surface_bias_);
}

std::optional<Pose> TrackingPipeline::predicted_start(const Frame& frame) const {
    // The paper's rule: the last successful pose (the previous frame's when it succeeded),
    // else the registration pose. When both frames carry the head pose, the head's own motion
    // between them is taken out, so only the anatomy's motion is left for ICP.
    if (last_success_) {
        const auto T_wc_now = T_world_camera(frame);
        const bool world = last_success_->T_world_camera && T_wc_now;
        Pose T_ref_model = world ? *last_success_->T_world_camera * last_success_->T_camera_model : last_success_->T_camera_model;
        // Frames far apart (a headset streaming at 5 fps): the anatomy moved further than ICP's
        // pairing reach (at 100 mm/s, 20 mm between frames), and tracking from the last pose
        // lagged onto wrong poses that passed the gate. There, start from the last velocity.
        const double dt = ticks_to_seconds(frame.host_ticks - last_success_->host_ticks);
        if (velocity_ && velocity_->in_world == world && dt > params_.predict_after_s && dt < 0.5) {
            const Vec3 w_rad = velocity_->angular_deg_s * dt * M_PI / 180.0;
            if (w_rad.norm() > 1e-12)
                T_ref_model.linear() = Eigen::AngleAxisd(w_rad.norm(), w_rad.normalized()).toRotationMatrix() * T_ref_model.linear();
            T_ref_model.translation() += velocity_->linear_mm_s * dt;
        }
        return world ? Pose(T_wc_now->inverse() * T_ref_model) : T_ref_model;
    }
    return registration_pose_;
}

bool TrackingPipeline::explains_enough(double box_fraction, const PointCloud& scene, const Pose& T_camera_model) const {
    if (box_fraction >= params_.gate.min_inlier_fraction) return true;
    SilhouetteSupportParams sp;
    sp.inlier_mm = tracking_params(params_.tracking_method).inlier_distance_mm;
    sp.box_margin_mm = params_.box_margin_mm;
    return silhouette_support(*model_target_, model_box_, scene, T_camera_model, sp).fraction() >=
           params_.gate.min_silhouette_fraction;
}

bool TrackingPipeline::track_from(const PointCloud& scene, const Pose& start, const Frame& frame, FrameResult& out,
                                  StepKind kind) {
    const bool handover = kind == StepKind::handover;
    const QualityGateParams& g = params_.gate;
    const PointCloud cropped =
        without_incidence_bias(crop_to_model_box(scene, model_box_, start, params_.box_margin_mm), start);
    out.scene_points = cropped.size();
    if (static_cast<int>(cropped.size()) < g.min_scene_points) {
        out.reason = PoseReason::too_few_points;
        return false;
    }
    const RefineResult r = refine(*model_target_, cropped, start, tracking_params(params_.tracking_method));
    out.rmse_mm = r.rmse_mm;
    out.inlier_fraction = r.inlier_fraction;
    out.T_camera_model = r.T_camera_model;
    const double support = r.inlier_fraction * static_cast<double>(cropped.size());
    const PoseReason why = r.rmse_mm > g.max_rmse_mm                                ? PoseReason::high_rmse
                           : !explains_enough(r.inlier_fraction, scene, r.T_camera_model) ? PoseReason::few_inliers
                           : (g.reject_ill_conditioned && r.ill_conditioned)          ? PoseReason::ill_conditioned
                           : !handover && support < g.min_support_ratio * registration_support_ ? PoseReason::low_support
                                                                                       : PoseReason::none;
    if (why != PoseReason::none) {
        out.reason = why;
        return false;
    }
    // A step the anatomy cannot have made in the time since the last accepted frame is a
    // slide along a weak direction (RMSE and inliers stay plausible there), not motion.
    // At the handover from registration the step is measured from the refined registration
    // pose with no time allowance. So is re-acquisition after a loss: while the anatomy was
    // hidden nothing says where it went, and a retry that converged away from where it was
    // last seen has been measured locking on 38 mm off with RMSE and inliers inside the gate
    // (tests/test_tracking.cpp); such a frame is left to global registration instead.
    const double dt = kind == StepKind::normal && last_success_
                          ? std::max(0.0, ticks_to_seconds(frame.host_ticks - last_success_->host_ticks))
                          : 0.0;
    if (!within_gate_rates(pose_error(r.T_camera_model, start, model_box_.center()), dt)) {
        out.reason = PoseReason::pose_jump;
        return false;
    }
    return true;
}

bool TrackingPipeline::within_gate_rates(const PoseError& step, double dt_s) const {
    const QualityGateParams& g = params_.gate;
    return step.translation_mm <= g.max_speed_mm_s * dt_s + g.jump_slack_mm &&
           step.rotation_deg <= g.max_rotation_rate_deg_s * dt_s + g.jump_slack_deg;
}

bool TrackingPipeline::reachable_since_last_seen(const Frame& frame, const Pose& T_camera_model) const {
    // A symmetric surface (the head's dome from 800 mm) has let two attempts agree on a flip,
    // 180 deg from where the head was tracked 0.2 s before: no anatomy turns that fast. The
    // gate's own rates bound it; after a long loss they allow anything.
    if (!last_success_) return true;
    const double dt = std::max(0.0, ticks_to_seconds(frame.host_ticks - last_success_->host_ticks));
    const auto T_wc = T_world_camera(frame);
    const bool world = T_wc && last_success_->T_world_camera;
    const Pose now = world ? Pose(*T_wc * T_camera_model) : T_camera_model;
    const Pose then = world ? Pose(*last_success_->T_world_camera * last_success_->T_camera_model)
                            : last_success_->T_camera_model;
    return within_gate_rates(pose_error(now, then, model_box_.center()), dt);
}

void TrackingPipeline::map_residuals_onto_model(const Frame& frame, const Pose& T_camera_model) {
    // The tool traced the anatomy where it lay when the fit ran; the first accepted pose says
    // where that surface is on the model (the paper's workflow: correct, then register).
    const PendingResiduals& r = *pending_residuals_;
    const auto T_wc = T_world_camera(frame);
    if (r.T_world_camera_fit && !T_wc) return;  // wait for a frame with the head pose
    // Where this pose puts the model in the fit frame's camera (the head moved since).
    const Pose T_fit_model = r.T_world_camera_fit ? Pose(r.T_world_camera_fit->inverse() * *T_wc * T_camera_model)
                                                  : T_camera_model;
    if (const auto T_fit_model_tools = pose_on_tool_points(T_fit_model)) {
        const PointCloud scene = remove_incidence_bias(*model_target_, r.fit_scene_camera, *T_fit_model_tools, *correction_);
        const SurfaceSamples samples = surface_residuals(*model_target_, scene, *T_fit_model_tools, correction_->region,
                                                         5.0, params_.surface_bias.dense_min_cos);
        surface_bias_ = dense_surface_bias_map(*model_target_, samples, params_.surface_bias);
        pending_residuals_.reset();
        return;
    }
    std::vector<Vec3> at_model;
    for (const auto& p : r.at) at_model.push_back(T_fit_model.inverse() * p);
    surface_bias_ = {};
    surface_bias_.mm = surface_bias_map(model_target_->cloud(), at_model, r.mm, params_.surface_bias);
    pending_residuals_.reset();
}

std::optional<Pose> TrackingPipeline::pose_on_tool_points(const Pose& start) const {
    const PendingResiduals& r = *pending_residuals_;
    if (r.fit_scene_camera.empty() || r.tool_camera.size() < 20) return std::nullopt;
    PointCloud tool;
    tool.points = r.tool_camera;
    IcpParams ip = refinement_params();
    ip.max_pair_distance_mm = 10.0;
    ip.parallel_pairs = false;
    const RefineResult on = refine(*model_target_, tool, start, ip);
    const PoseError moved = pose_error(on.T_camera_model, start, model_box_.center());
    if (on.ill_conditioned || on.rmse_mm > 1.0 || on.inlier_fraction < 0.8 || moved.translation_mm > 10.0 ||
        moved.rotation_deg > 5.0)
        return std::nullopt;
    return on.T_camera_model;
}

void TrackingPipeline::accept(const Frame& frame, FrameResult& out) {
    out.state = TrackingState::tracking;
    out.reason = PoseReason::none;
    out.pose_valid = true;
    if (pending_residuals_) map_residuals_onto_model(frame, out.T_camera_model);
    if (correction_ && !correction_region_model_)
        correction_region_model_ = transform_region(correction_->region, out.T_camera_model.inverse());
    last_accepted_pose_ = out.T_camera_model;
    const auto T_wc = T_world_camera(frame);
    if (T_wc) out.T_world_model = *T_wc * out.T_camera_model;
    if (last_success_) {
        const double dt = ticks_to_seconds(frame.host_ticks - last_success_->host_ticks);
        if (dt > 1e-4 && dt < 0.5) {
            const bool world = T_wc && last_success_->T_world_camera;
            const Pose now = world ? *out.T_world_model : out.T_camera_model;
            const Pose before = world ? *last_success_->T_world_camera * last_success_->T_camera_model
                                      : last_success_->T_camera_model;
            ModelVelocity v;
            v.in_world = world;
            v.linear_mm_s = (now.translation() - before.translation()) / dt;
            v.angular_deg_s = rotation_vector_deg(now.linear() * before.linear().transpose()) / dt;
            if (velocity_ && velocity_->in_world == world) {
                const double a = params_.velocity_smoothing;
                v.linear_mm_s = a * v.linear_mm_s + (1 - a) * velocity_->linear_mm_s;
                v.angular_deg_s = a * v.angular_deg_s + (1 - a) * velocity_->angular_deg_s;
            }
            velocity_ = v;
        } else {
            velocity_.reset();  // after a gap the old motion says nothing about this one
        }
    }
    out.velocity = velocity_;
    last_success_ = Accepted{out.T_camera_model, T_wc, frame.host_ticks};
    failures_ = 0;
    if (state_ == TrackingState::lost) ++counters_.recoveries;
    state_ = TrackingState::tracking;
    ++counters_.tracked;
}

void TrackingPipeline::search(const Frame& frame, FrameResult& out) {
    const auto t0 = Clock::now();
    out.registered = true;
    register_requested_ = false;
    ++counters_.registrations;
    const PointCloud raw = region_cloud(frame, params_.registration_pixel_stride);
    const PointCloud scene = corrected(raw, std::nullopt);
    out.scene_points = scene.size();
    auto fail = [&](PoseReason why) {
        out.reason = why;
        out.registration_ms = ms_since(t0);
        ++counters_.registrations_failed;
    };
    if (static_cast<int>(scene.size()) < params_.gate.min_scene_points) return fail(PoseReason::too_few_points);
    const GlobalResult g = global_->register_scene(scene, earlier_poses_at(frame));
    remember_valid_poses(frame, g);
    if (!g.valid || (params_.require_confirmed_registration && !g.confirmed)) {
        out.T_camera_model = g.T_camera_model;  // the best candidate, for the picture of a refusal
        return fail(PoseReason::registration_failed);
    }
    // Refine on every region pixel near the model, then settle the handover on the tracking
    // stride so the support the gate compares against is counted the way tracking counts it.
    // The correction as it stands with the model where registration found it (correction_at).
    const PointCloud placed = corrected(raw, g.T_camera_model);
    const PointCloud near = without_incidence_bias(crop_to_model_box(placed, model_box_, g.T_camera_model, params_.box_margin_mm),
                                                   g.T_camera_model);
    const RefineResult r = refine(*model_target_, near, g.T_camera_model, refinement_params());
    out.T_camera_model = r.T_camera_model;  // what a refusal's picture shows, with its figures
    out.rmse_mm = r.rmse_mm;
    out.inlier_fraction = r.inlier_fraction;
    if (r.rmse_mm > params_.max_registration_rmse_mm || !explains_enough(r.inlier_fraction, placed, r.T_camera_model) ||
        r.ill_conditioned)
        return fail(r.rmse_mm > params_.max_registration_rmse_mm ? PoseReason::high_rmse
                    : r.ill_conditioned                          ? PoseReason::ill_conditioned
                                                                 : PoseReason::few_inliers);
    if (!reachable_since_last_seen(frame, r.T_camera_model)) return fail(PoseReason::pose_jump);
    tracking_stride_ = tracking_stride_at(r.T_camera_model);
    const PointCloud tracking_scene = tracking_scene_near(frame, r.T_camera_model);
    if (!track_from(tracking_scene, r.T_camera_model, frame, out, StepKind::handover)) return fail(out.reason);
    registration_pose_ = out.T_camera_model;
    registration_support_ = out.inlier_fraction * static_cast<double>(out.scene_points);
    earlier_poses_.clear();  // a track starts: the next registration is a new search
    last_success_.reset();  // a new track starts here: no velocity across the registration
    velocity_.reset();
    out.registration_ms = ms_since(t0);
    accept(frame, out);
}

std::vector<Pose> TrackingPipeline::earlier_poses_at(const Frame& frame) {
    const auto T_wc = T_world_camera(frame);
    std::erase_if(earlier_poses_, [&](const EarlierPose& e) {
        const double age_s = ticks_to_seconds(frame.host_ticks - e.found_ticks);
        return age_s < 0.0 || age_s > params_.registration_memory_s || e.in_world != T_wc.has_value();
    });
    std::vector<Pose> T_camera_model;
    for (const EarlierPose& e : earlier_poses_)
        T_camera_model.push_back(e.in_world ? Pose(T_wc->inverse() * e.T_reference_model) : e.T_reference_model);
    return T_camera_model;
}

void TrackingPipeline::remember_valid_poses(const Frame& frame, const GlobalResult& g) {
    constexpr std::size_t kMaxEarlierPoses = 4;  // each costs a polish on the next frame
    std::vector<ValidPose> best = params_.registration_memory_s > 0.0 ? g.valid_poses : std::vector<ValidPose>{};
    std::stable_sort(best.begin(), best.end(), [](const auto& a, const auto& b) { return a.overlap > b.overlap; });
    if (best.size() > kMaxEarlierPoses) best.resize(kMaxEarlierPoses);
    const auto T_wc = T_world_camera(frame);
    std::vector<EarlierPose> kept;
    for (const ValidPose& v : best)
        kept.push_back({T_wc ? Pose(*T_wc * v.T_camera_model) : v.T_camera_model, T_wc.has_value(),
                        v.earlier >= 0 ? earlier_poses_[static_cast<std::size_t>(v.earlier)].found_ticks
                                       : frame.host_ticks});
    earlier_poses_ = std::move(kept);
}

void TrackingPipeline::track(const Frame& frame, FrameResult& out, StepKind kind) {
    const std::optional<Pose> start = predicted_start(frame);
    if (!start) return search(frame, out);
    const PointCloud scene = tracking_scene_near(frame, *start);
    if (track_from(scene, *start, frame, out, kind)) return accept(frame, out);
    ++failures_;
    ++counters_.lost;
    state_ = TrackingState::lost;
    velocity_.reset();
    out.pose_valid = false;
}

FrameResult TrackingPipeline::process(const Frame& frame) {
    const auto t0 = Clock::now();
    FrameResult out;
    out.frame_sequence = frame.sequence;
    out.host_ticks = frame.host_ticks;
    out.correction_refused = correction_refused_.has_value();
    ++counters_.frames;
    if (!frame.consistent() || frame.width != camera_->width() || frame.height != camera_->height()) {
        // Never TRACKING without this frame's pose, here too.
        out.state = state_ == TrackingState::tracking ? TrackingState::lost : state_;
        out.reason = PoseReason::no_camera;
        return out;
    }
    if (paused_) {
        out.state = state_;
        out.reason = PoseReason::paused;
    } else if (state_ == TrackingState::lost && failures_ >= params_.lost_after_failures) {
        // Re-register, but first try the cheap local track from the last success: after a
        // brief occlusion the anatomy is usually still where it was.
        track(frame, out, StepKind::reacquire);
        if (!out.pose_valid) {
            FrameResult searched;
            searched.frame_sequence = out.frame_sequence;
            searched.host_ticks = out.host_ticks;
            search(frame, searched);
            out = searched;
        }
    } else if (state_ == TrackingState::searching || register_requested_) {
        search(frame, out);
        if (!out.pose_valid && state_ == TrackingState::tracking) state_ = TrackingState::lost;
    } else {
        track(frame, out);
    }
    if (!out.pose_valid) {  // never hand out a rejected pose
        if (!out.T_camera_model.isApprox(Pose::Identity())) out.refused_T_camera_model = out.T_camera_model;
        out.T_camera_model = Pose::Identity();
    }
    // Never TRACKING without this frame's pose (a paused frame, one the camera does not fit).
    out.state = out.pose_valid ? TrackingState::tracking
                : state_ == TrackingState::tracking ? TrackingState::lost : state_;
    out.processing_ms = ms_since(t0);
    return out;
}

DepthCorrectionFit TrackingPipeline::fit_correction(const Frame& frame, const std::vector<Vec3>& tool_points,
                                                    RegionFrame points_frame) {
    std::vector<Vec3> tool_camera = tool_points;
    if (points_frame == RegionFrame::world) {
        const auto T_wc = T_world_camera(frame);
        if (!T_wc) throw std::invalid_argument("world-frame tool points, but the last frame carried no T_world_rig");
        const Pose T_cw = T_wc->inverse();
        for (auto& p : tool_camera) p = T_cw * p;
    }
    if (tool_camera.size() < 3) throw std::invalid_argument("fewer than 3 tool points");
    Vec3 centre = Vec3::Zero();
    for (const auto& p : tool_camera) centre += p;
    centre /= static_cast<double>(tool_camera.size());
    double radius = 0.0;
    for (const auto& p : tool_camera) radius = std::max(radius, (p - centre).norm());
    const SphereRegion region{centre, radius + params_.correction_region_margin_mm};
    // Tool points pair as far as the limits let a correction reach: a surface facing the camera
    // may read max_offset far, and the bias grows with tilt by up to half as much again at the
    // tilts the fit uses. With pairing fixed at 15 mm, a PLA print whose limit was raised to
    // 20 mm (as docs/cli.md says) paired 44 of its 100 tool points and was refused.
    DepthCorrectionParams cp = params_.correction;
    cp.max_pair_distance_mm = std::max(cp.max_pair_distance_mm, 1.5 * params_.correction_limits.max_offset_mm);
    DepthCorrectionFit fit = fit_depth_correction_along_rays(frame, *camera_, tool_camera, region, cp);
    if (auto why = implausible_correction(fit, params_.correction_limits)) {
        correction_refused_ = *why;
        throw std::invalid_argument("correction refused: " + *why + "; tracking goes on with " +
                                    (correction_ ? "the previous correction" : "no correction"));
    }
    correction_refused_.reset();
    correction_ = fit.correction;
    correction_region_model_.reset();
    surface_bias_ = {};  // the old map measured what the old correction left
    pending_residuals_.reset();
    if (params_.correction_surface_map && !fit.residual_at.empty()) {
        PendingResiduals r;
        r.at = fit.residual_at;
        r.mm = fit.residual_mm;
        r.T_world_camera_fit = T_world_camera(frame);
        if (params_.correction_surface_map_from_frame) {
            r.fit_scene_camera = corrected(region_cloud(frame, 1), std::nullopt);
            r.tool_camera = tool_camera;
        }
        pending_residuals_ = std::move(r);
    }
    return fit;
}

}  // namespace easyreg
