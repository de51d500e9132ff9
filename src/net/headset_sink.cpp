#include "easyreg/net/headset_sink.hpp"

namespace easyreg::net {

PoseMessage pose_message(const session::SessionFrame& f) {
    const FrameResult& r = *f.result;
    PoseMessage m;
    m.frame_sequence = r.frame_sequence;
    m.host_ticks = r.host_ticks;
    m.state = r.state;
    m.reason = r.reason;
    if (r.pose_valid) m.flags |= pose_flags::kPoseValid;
    if (r.T_world_model) m.flags |= pose_flags::kWorldPose;
    if (f.catch_up) m.flags |= pose_flags::kCatchUp;
    // The velocity refers to the pose the flags name: none when it was measured in the other frame
    // (the first frame with a rig pose after frames without one).
    if (r.pose_valid && r.velocity && r.velocity->in_world == r.T_world_model.has_value()) m.flags |= pose_flags::kVelocityValid;
    if (r.registered) m.flags |= pose_flags::kRegistered;
    if (r.correction_refused) m.flags |= pose_flags::kCorrectionRefused;
    m.T_camera_model = r.T_camera_model;
    if (r.T_world_model) m.T_world_model = *r.T_world_model;
    m.rmse_mm = static_cast<float>(r.rmse_mm);
    m.inlier_fraction = static_cast<float>(r.inlier_fraction);
    m.scene_points = static_cast<std::uint32_t>(r.scene_points);
    if (r.velocity) {
        m.linear_velocity_mm_s = r.velocity->linear_mm_s.cast<float>();
        m.angular_velocity_deg_s = r.velocity->angular_deg_s.cast<float>();
    }
    m.latency_ms = static_cast<float>(std::chrono::duration<double, std::milli>(session::Clock::now() - f.received).count());
    return m;
}

void HeadsetSink::on_frame(const session::SessionFrame& f) {
    if (f.result && f.connection != 0) send_(f.connection, pose_message(f));
}

void HeadsetSink::on_status(const session::StatusEvent& status, std::uint64_t connection) {
    if (connection != 0) send_(connection, StatusMessage{session::status_to_json(status)});
}

}  // namespace easyreg::net
