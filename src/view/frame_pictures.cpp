#include "easyreg/view/frame_pictures.hpp"

#include <cstdio>

namespace easyreg::view {

SceneView scene_view(const session::SessionFrame& f) {
    SceneView v;
    v.frame = f.frame.get();
    v.camera = f.camera.get();
    v.T_rig_camera = f.T_rig_camera;
    v.correction = f.correction;
    v.region = f.region;
    v.region_frame = f.region_frame;
    return v;
}

DrawnPose drawn_pose(const session::SessionFrame& f) {
    if (!f.result) return {};
    if (f.result->pose_valid) return {f.result->T_camera_model, false};
    if (f.result->refused_T_camera_model) return {f.result->refused_T_camera_model, true};
    return {};
}

std::vector<std::string> caption_lines(const session::SessionFrame& f) {
    char line[256];
    if (!f.result) {
        std::snprintf(line, sizeof line, "frame %llu: not processed (a newer frame replaced it)",
                      static_cast<unsigned long long>(f.frame->sequence));
        return {line};
    }
    const FrameResult& r = *f.result;
    std::snprintf(line, sizeof line, "%s   RMSE %.2f mm   inliers %.0f %%   %zu scene points   frame %llu", state_name(r.state),
                  r.rmse_mm, 100.0 * r.inlier_fraction, r.scene_points, static_cast<unsigned long long>(r.frame_sequence));
    std::vector<std::string> out{line};
    if (r.registered && r.pose_valid) std::snprintf(line, sizeof line, "registered in %.0f ms", r.registration_ms);
    else if (r.registered && r.refused_T_camera_model)
        std::snprintf(line, sizeof line, "registration refused: %s (best candidate in red, %.0f ms)", reason_name(r.reason),
                      r.registration_ms);
    else if (r.registered) std::snprintf(line, sizeof line, "registration found no pose: %s (%.0f ms)", reason_name(r.reason), r.registration_ms);
    else if (!r.pose_valid) std::snprintf(line, sizeof line, "no pose: %s", reason_name(r.reason));
    else std::snprintf(line, sizeof line, "tracking: %.1f ms latency", f.latency_ms);
    out.emplace_back(line);
    return out;
}

FrameDrawing frame_drawing(const session::SessionFrame& f, const PointCloud& model, const ResidualColours& colours) {
    FrameDrawing d{scene_view(f), {}, {}};
    const DrawnPose pose = drawn_pose(f);
    d.style = {colours, pose.refused};
    if (pose.T_camera_model) d.points = visible_model_points(d.view, model, *pose.T_camera_model);
    return d;
}

RgbImage snapshot_picture(const session::SessionFrame& f, const PointCloud& model, const ResidualColours& colours) {
    const FrameDrawing d = frame_drawing(f, model, colours);
    return render_snapshot(d.view, d.points, d.style, caption_lines(f));
}

}  // namespace easyreg::view
