#include "easyreg/session/poses_sink.hpp"

#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/io/json_codec.hpp"

namespace easyreg::session {

using nlohmann::json;

json frame_result_to_json(const FrameResult& r) {
    json j = {{"sequence", r.frame_sequence}, {"host_ticks", r.host_ticks}, {"state", state_name(r.state)},
              {"reason", reason_name(r.reason)}, {"pose_valid", r.pose_valid},
              {"T_camera_model", pose_to_json(r.T_camera_model)},
              {"T_world_model", r.T_world_model ? pose_to_json(*r.T_world_model) : json(nullptr)},
              {"rmse_mm", r.rmse_mm}, {"inlier_fraction", r.inlier_fraction}, {"scene_points", r.scene_points},
              {"registered", r.registered}, {"registration_ms", r.registration_ms},
              {"processing_ms", r.processing_ms}, {"velocity", nullptr}};
    if (r.velocity)
        j["velocity"] = {{"linear_mm_s", vec3_to_json(r.velocity->linear_mm_s)},
                         {"angular_deg_s", vec3_to_json(r.velocity->angular_deg_s)}, {"in_world", r.velocity->in_world}};
    return j;
}

PosesJsonlSink::PosesJsonlSink(const std::filesystem::path& path) : path_(path), out_(path, std::ios::trunc) {
    if (!out_) throw OutputError(path.string() + ": cannot write");
}

void PosesJsonlSink::on_frame(const SessionFrame& f) {
    if (!f.result) return;
    out_ << dump_json(frame_result_to_json(*f.result)) << '\n';
    if (!out_) throw OutputError(path_.string() + ": write failed");
}

void PosesJsonlSink::on_close() {
    out_.close();
    if (!out_) throw OutputError(path_.string() + ": write failed");
}

}  // namespace easyreg::session
