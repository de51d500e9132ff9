#include "easyreg/session/report.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "easyreg/core/stats.hpp"
#include "easyreg/core/ticks.hpp"

namespace easyreg::session {
namespace {

using nlohmann::json;

Spread spread(const std::vector<double>& v) {
    Spread s;
    s.n = v.size();
    if (v.empty()) return s;
    s.median = quantile(v, 0.5);
    s.p95 = quantile(v, 0.95);
    s.p99 = quantile(v, 0.99);
    s.max = *std::max_element(v.begin(), v.end());
    return s;
}

template <typename T>
json opt(const std::optional<T>& v) {
    return v ? json(*v) : json(nullptr);
}

json spread_json(const Spread& s) {
    return {{"median", opt(s.median)}, {"p95", opt(s.p95)}, {"p99", opt(s.p99)}, {"max", opt(s.max)}, {"n", s.n}};
}

std::vector<OcclusionReport> occlusions(const std::vector<FrameOutcome>& frames) {
    std::vector<double> pixels;
    for (const auto& f : frames)
        if (f.anatomy_pixels > 0) pixels.push_back(static_cast<double>(f.anatomy_pixels));
    std::vector<OcclusionReport> out;
    if (pixels.empty()) return out;
    const double limit = 0.05 * median(pixels);
    std::size_t i = 0;
    while (i < frames.size()) {
        if (static_cast<double>(frames[i].anatomy_pixels) >= limit) {
            ++i;
            continue;
        }
        OcclusionReport o;
        o.start_frame = i;
        while (i < frames.size() && static_cast<double>(frames[i].anatomy_pixels) < limit) ++i;
        o.end_frame = i;  // first visible frame again (or the end)
        o.frames = o.end_frame - o.start_frame;
        for (std::size_t k = o.start_frame; k < frames.size(); ++k)
            if (frames[k].answered && frames[k].state != TrackingState::tracking) {
                o.lost_after_frames = k - o.start_frame + 1;
                break;
            }
        if (o.end_frame < frames.size())
            for (std::size_t k = o.end_frame; k < frames.size(); ++k)
                if (frames[k].answered && frames[k].pose_valid) {
                    o.tracking_again_after_s = frames[k].t_s - frames[o.end_frame].t_s;
                    break;
                }
        out.push_back(o);
    }
    return out;
}

}  // namespace

SessionReport score_session(const std::vector<FrameOutcome>& frames, const ReportContext& ctx) {
    SessionReport r;
    std::vector<double> latency, round_trip, trans, rot, registration_frames;
    std::optional<std::size_t> first_tracking;
    TrackingState previous = TrackingState::searching;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto& f = frames[i];
        if (!f.answered) continue;
        ++r.frames_processed;
        if (!f.pose_valid) ++r.not_tracking_reasons[reason_name(f.reason)];
        // Tracking latency is over frames the tracker handled as they came: frames that ran
        // global registration, and those that waited for it, are reported apart.
        if (f.registered) registration_frames.push_back(f.server_latency_ms);
        if (f.catch_up) ++r.catch_up_frames;
        else if (!f.registered) latency.push_back(f.server_latency_ms);
        if (f.round_trip_ms && !f.catch_up && !f.registered) round_trip.push_back(*f.round_trip_ms);
        if (f.state == TrackingState::lost) ++r.lost_frames;
        if (f.state == TrackingState::searching) ++r.searching_frames;
        if (f.state == TrackingState::tracking && previous == TrackingState::lost) ++r.recoveries;
        previous = f.state;
        if (!f.pose_valid) continue;
        ++r.tracked_frames;
        if (!first_tracking) first_tracking = i;
        if (f.T_camera_model_truth) {
            const PoseError e = pose_error(f.T_camera_model, *f.T_camera_model_truth, ctx.model_centre);
            trans.push_back(e.translation_mm);
            rot.push_back(e.rotation_deg);
            if (e.translation_mm > ctx.wrong_threshold_mm) ++r.wrong_but_tracking;
        }
    }
    r.frames_sent = frames.size();
    r.frames_dropped = frames.size() - r.frames_processed;
    r.registration.time_ms = ctx.registration_ms;
    if (first_tracking) {
        const auto& f = frames[*first_tracking];
        r.registration.first_tracking_frame = *first_tracking;
        r.registration.first_tracking_s = f.answered_s;
        if (f.T_camera_model_truth) {
            const PoseError e = pose_error(f.T_camera_model, *f.T_camera_model_truth, ctx.model_centre);
            r.registration.rotation_error_deg = e.rotation_deg;
            r.registration.translation_error_mm = e.translation_mm;
        }
    }
    r.latency_ms = spread(latency);
    r.round_trip_ms = spread(round_trip);
    r.translation_error_mm = spread(trans);
    r.rotation_error_deg = spread(rot);
    r.registration_frame_latency_ms = spread(registration_frames);
    r.registration_frames = registration_frames.size();
    r.occlusions = occlusions(frames);
    return r;
}

json report_to_json(const SessionReport& r) {
    json occ = json::array();
    for (const auto& o : r.occlusions)
        occ.push_back({{"start_frame", o.start_frame}, {"end_frame", o.end_frame}, {"frames", o.frames},
                       {"lost_after_frames", opt(o.lost_after_frames)},
                       {"tracking_again_after_s", opt(o.tracking_again_after_s)}});
    const json report = {
        {"frames", {{"sent", r.frames_sent}, {"processed", r.frames_processed}, {"dropped", r.frames_dropped}}},
        {"registration",
         {{"time_ms", opt(r.registration.time_ms)}, {"first_tracking_frame", opt(r.registration.first_tracking_frame)},
          {"first_tracking_s", opt(r.registration.first_tracking_s)},
          {"rotation_error_deg", opt(r.registration.rotation_error_deg)},
          {"translation_error_mm", opt(r.registration.translation_error_mm)}}},
        {"tracking",
         {{"latency_ms", spread_json(r.latency_ms)}, {"round_trip_ms", spread_json(r.round_trip_ms)},
          {"translation_error_mm", spread_json(r.translation_error_mm)},
          {"rotation_error_deg", spread_json(r.rotation_error_deg)}, {"tracked_frames", r.tracked_frames},
          {"lost_frames", r.lost_frames}, {"searching_frames", r.searching_frames},
          {"catch_up_frames", r.catch_up_frames}, {"registration_frames", r.registration_frames},
          {"registration_frame_latency_ms", spread_json(r.registration_frame_latency_ms)},
          {"recoveries", r.recoveries}, {"wrong_but_tracking", r.wrong_but_tracking},
          {"not_tracking_reasons", r.not_tracking_reasons}}},
        {"occlusions", occ}};
    return report;
}

FrameOutcome outcome_of(const SessionFrame& f) {
    const FrameResult& r = *f.result;
    FrameOutcome o;
    o.sequence = r.frame_sequence;
    o.T_camera_model_truth = f.T_camera_model_truth;
    o.answered = true;
    o.state = r.state;
    o.reason = r.reason;
    o.registered = r.registered;
    o.pose_valid = r.pose_valid;
    o.catch_up = f.catch_up;
    o.T_camera_model = r.T_camera_model;
    o.server_latency_ms = f.latency_ms;
    return o;
}

void ReportSink::on_frame(const SessionFrame& f) {
    if (!f.result || !f.frame) return;
    std::lock_guard lock(mutex_);
    if (!first_ticks_) first_ticks_ = f.frame->host_ticks;
    // A recording's time is its own: when each frame was taken, plus the pipeline's time on it.
    FrameOutcome o = outcome_of(f);
    o.t_s = ticks_to_seconds(f.frame->host_ticks - *first_ticks_);
    o.server_latency_ms = f.result->processing_ms;
    o.answered_s = o.t_s + f.result->processing_ms * 1e-3;
    outcomes_.push_back(o);
}

void ReportSink::on_status(const StatusEvent& status, std::uint64_t) {
    if (const auto* r = std::get_if<Registered>(&status)) {
        std::lock_guard lock(mutex_);
        if (!registration_ms_) registration_ms_ = r->registration_ms;
    }
}

std::vector<FrameOutcome> ReportSink::outcomes() const {
    std::lock_guard lock(mutex_);
    return outcomes_;
}

std::optional<double> ReportSink::registration_ms() const {
    std::lock_guard lock(mutex_);
    return registration_ms_;
}

bool ReportSink::has_truth() const {
    std::lock_guard lock(mutex_);
    return std::any_of(outcomes_.begin(), outcomes_.end(), [](const FrameOutcome& o) { return o.T_camera_model_truth.has_value(); });
}

}  // namespace easyreg::session
