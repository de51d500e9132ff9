#include "easyreg/net/session_report.hpp"

#include "easyreg/stats.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

namespace easyreg::net {
namespace {

using nlohmann::json;

json spread(const std::vector<double>& v) {
    if (v.empty()) return {{"median", nullptr}, {"p95", nullptr}, {"p99", nullptr}, {"max", nullptr}, {"n", 0}};
    return {{"median", quantile(v, 0.5)}, {"p95", quantile(v, 0.95)}, {"p99", quantile(v, 0.99)},
            {"max", *std::max_element(v.begin(), v.end())}, {"n", v.size()}};
}

struct Errors {
    double translation_mm, rotation_deg;
};

Errors errors(const Pose& est, const Pose& truth, const Vec3& centre) {
    return {(est * centre - truth * centre).norm(), rotation_angle_deg(est.linear() * truth.linear().transpose())};
}

json occlusions(const std::vector<FrameOutcome>& frames) {
    std::vector<double> pixels;
    for (const auto& f : frames)
        if (f.anatomy_pixels > 0) pixels.push_back(static_cast<double>(f.anatomy_pixels));
    json out = json::array();
    if (pixels.empty()) return out;
    const double limit = 0.05 * quantile(pixels, 0.5);
    std::size_t i = 0;
    while (i < frames.size()) {
        if (static_cast<double>(frames[i].anatomy_pixels) >= limit) {
            ++i;
            continue;
        }
        const std::size_t start = i;
        while (i < frames.size() && static_cast<double>(frames[i].anatomy_pixels) < limit) ++i;
        const std::size_t end = i;  // first visible frame again (or the end)
        json o = {{"start_frame", start}, {"end_frame", end}, {"frames", end - start}};
        // Frames until a POSE said not TRACKING (counting from the first occluded frame).
        o["lost_after_frames"] = nullptr;
        for (std::size_t k = start; k < frames.size(); ++k)
            if (frames[k].answered && frames[k].state != TrackingState::tracking) {
                o["lost_after_frames"] = k - start + 1;
                break;
            }
        o["tracking_again_after_s"] = nullptr;
        if (end < frames.size())
            for (std::size_t k = end; k < frames.size(); ++k)
                if (frames[k].answered && frames[k].pose_valid) {
                    o["tracking_again_after_s"] = frames[k].t_s - frames[end].t_s;
                    break;
                }
        out.push_back(o);
    }
    return out;
}

}  // namespace

std::string session_report_json(const std::vector<FrameOutcome>& frames, const ReportContext& ctx) {
    std::size_t answered = 0, tracked = 0, lost = 0, searching = 0, wrong = 0, recoveries = 0, catch_up = 0;
    std::vector<double> latency, round_trip, trans, rot, registration_frames;
    std::map<std::string, int> reasons;
    std::optional<std::size_t> first_tracking;
    TrackingState previous = TrackingState::searching;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto& f = frames[i];
        if (!f.answered) continue;
        ++answered;
        if (!f.pose_valid) ++reasons[reason_name(f.reason)];
        // Tracking latency is over frames the tracker handled as they came: frames that ran
        // global registration, and those that waited for it, are reported apart.
        if (f.registered) registration_frames.push_back(f.server_latency_ms);
        if (f.catch_up) ++catch_up;
        else if (!f.registered) latency.push_back(f.server_latency_ms);
        if (f.round_trip_ms && !f.catch_up && !f.registered) round_trip.push_back(*f.round_trip_ms);
        if (f.state == TrackingState::lost) ++lost;
        if (f.state == TrackingState::searching) ++searching;
        if (f.state == TrackingState::tracking && previous == TrackingState::lost) ++recoveries;
        previous = f.state;
        if (!f.pose_valid) continue;
        ++tracked;
        if (!first_tracking) first_tracking = i;
        if (f.T_camera_model_truth) {
            const Errors e = errors(f.T_camera_model, *f.T_camera_model_truth, ctx.model_centre);
            trans.push_back(e.translation_mm);
            rot.push_back(e.rotation_deg);
            if (e.translation_mm > ctx.wrong_threshold_mm) ++wrong;
        }
    }
    json registration = {{"time_ms", ctx.registration_ms ? json(*ctx.registration_ms) : json(nullptr)},
                         {"first_tracking_frame", nullptr}, {"first_tracking_s", nullptr},
                         {"rotation_error_deg", nullptr}, {"translation_error_mm", nullptr}};
    if (first_tracking) {
        const auto& f = frames[*first_tracking];
        registration["first_tracking_frame"] = *first_tracking;
        if (f.answered_s) registration["first_tracking_s"] = *f.answered_s;
        if (f.T_camera_model_truth) {
            const Errors e = errors(f.T_camera_model, *f.T_camera_model_truth, ctx.model_centre);
            registration["rotation_error_deg"] = e.rotation_deg;
            registration["translation_error_mm"] = e.translation_mm;
        }
    }
    const json report = {
        {"frames", {{"sent", frames.size()}, {"processed", answered}, {"dropped", frames.size() - answered}}},
        {"registration", registration},
        {"tracking",
         {{"latency_ms", spread(latency)}, {"round_trip_ms", spread(round_trip)},
          {"translation_error_mm", spread(trans)}, {"rotation_error_deg", spread(rot)},
          {"tracked_frames", tracked}, {"lost_frames", lost}, {"searching_frames", searching},
          {"catch_up_frames", catch_up}, {"registration_frames", registration_frames.size()},
          {"registration_frame_latency_ms", spread(registration_frames)},
          {"recoveries", recoveries}, {"wrong_but_tracking", wrong}, {"not_tracking_reasons", reasons}}},
        {"occlusions", occlusions(frames)}};
    return report.dump(2);
}

}  // namespace easyreg::net
