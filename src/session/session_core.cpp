#include "easyreg/session/session_core.hpp"

#include <algorithm>

#include "easyreg/core/stats.hpp"
#include "sink_runner.hpp"

namespace easyreg::session {

struct SessionCore::SinkRunner : detail::SinkThread {
    using detail::SinkThread::SinkThread;
};

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

SessionCore::SessionCore(TrackingPipeline& pipeline, SessionCoreParams params)
    : pipeline_(pipeline),
      params_(params),
      server_camera_(pipeline.camera_ptr()),
      server_correction_(pipeline.correction()) {}

SessionCore::~SessionCore() {
    for (auto& s : sinks_) s->close();
}

void SessionCore::add_sink(std::shared_ptr<SessionSink> sink, SinkOptions options) {
    sinks_.push_back(std::make_unique<SinkRunner>(std::move(sink), std::move(options),
                                                  [this](std::string what) { report(SessionError{std::move(what)}); }));
}

void SessionCore::report(StatusEvent event, std::uint64_t connection) {
    std::lock_guard lock(reported_mutex_);
    reported_.emplace_back(std::move(event), connection);
}

void SessionCore::submit(SessionEvent event) {
    std::lock_guard lock(submitted_mutex_);
    submitted_.push_back(std::move(event));
}

void SessionCore::apply_submitted() {
    std::vector<SessionEvent> submitted;
    {
        std::lock_guard lock(submitted_mutex_);
        submitted.swap(submitted_);
    }
    for (auto& e : submitted) {
        try {
            apply(SourceEvent{std::move(e), connection_});
        } catch (const std::exception& ex) {
            emit_status(SessionError{ex.what()}, connection_);
        }
    }
}

void SessionCore::drain_sinks() {
    // What sinks report while they empty their queues (a recording that fails at the end) is
    // delivered too, before anything closes.
    for (int round = 0; round < 3; ++round) {
        for (auto& s : sinks_) s->drain();
        {
            std::lock_guard lock(reported_mutex_);
            if (reported_.empty()) return;
        }
        deliver_reported();
    }
}

void SessionCore::deliver_reported() {
    std::vector<std::pair<StatusEvent, std::uint64_t>> reported;
    {
        std::lock_guard lock(reported_mutex_);
        reported.swap(reported_);
    }
    // Reported from outside the loop without a connection: the current headset's concern.
    for (auto& [event, connection] : reported) emit_status(std::move(event), connection ? connection : connection_);
}

void SessionCore::emit_status(StatusEvent event, std::uint64_t connection) {
    if (defer_status_) {  // a frame's own status follows its SessionFrame (POSE, then STATUS)
        deferred_.emplace_back(std::move(event), connection);
        return;
    }
    for (auto& s : sinks_) s->push(detail::StatusItem{event, connection}, blocking_);
}

SessionCounts SessionCore::counts() const {
    std::lock_guard lock(counts_mutex_);
    return counts_;
}

SessionCounts SessionCore::lifetime_counts() const {
    std::lock_guard lock(counts_mutex_);
    return lifetime_;
}

std::vector<SinkCounts> SessionCore::sink_counts() const {
    std::vector<SinkCounts> out;
    for (const auto& s : sinks_) out.push_back(s->counts());
    return out;
}

void SessionCore::apply(const SourceEvent& e) {
    for (auto& s : sinks_) s->push(detail::EventItem{e.event, e.connection}, blocking_);
    apply_event(e);
    if (pipeline_.state() != reported_state_) {
        emit_status(StateChanged{reported_state_, pipeline_.state(), PoseReason::none, 0, 0}, e.connection);
        reported_state_ = pipeline_.state();
        std::lock_guard lock(counts_mutex_);
        counts_.state = lifetime_.state = pipeline_.state();
    }
}

void SessionCore::apply_event(const SourceEvent& e) {
    if (std::holds_alternative<SessionEnd>(e.event)) {
        if (e.connection == connection_) connection_ = 0;  // no more status lines for it
        return;
    }
    if (const auto* start = std::get_if<SessionStart>(&e.event)) {
        // A new headset session starts clean: its own camera (or the server's), no region, the
        // server's correction only, nothing pending from the last headset, counts from zero.
        pipeline_.set_camera(start->camera ? start->camera : server_camera_);
        pipeline_.set_T_rig_camera(start->T_rig_camera.value_or(Pose::Identity()));
        pipeline_.set_region(std::monostate{}, RegionFrame::camera);
        pipeline_.set_correction(server_correction_);
        pending_tool_points_.reset();
        pipeline_.reset();
        connection_ = e.connection;
        camera_source_ = start->camera_source;
        camera_warning_ = start->camera_warning;
        if (!camera_warning_.empty()) emit_status(SessionWarning{camera_warning_}, e.connection);
        last_ticks_.reset();
        ticks_warned_ = false;
        std::lock_guard lock(counts_mutex_);
        counts_ = {};
        latency_window_ms_.clear();
        received_at_tick_ = processed_at_tick_ = 0;
        return;
    }
    if (const auto* r = std::get_if<RoiMessage>(&e.event)) {
        pipeline_.set_region(r->region, r->frame);
        pipeline_.request_registration();
        emit_status(RoiSet{r->region, r->frame}, e.connection);
    } else if (const auto* t = std::get_if<ToolPointsMessage>(&e.event)) {
        pending_tool_points_ = *t;  // fitted against the next frame's surface
        emit_status(ToolPointsReceived{t->points_mm.size()}, e.connection);
    } else if (const auto* c = std::get_if<CommandMessage>(&e.event)) {
        switch (c->command) {
            case Command::register_now: pipeline_.request_registration(); break;
            case Command::reset: pipeline_.reset(); break;
            case Command::pause: pipeline_.set_paused(true); break;
            case Command::resume: pipeline_.set_paused(false); break;
            case Command::snapshot: break;  // for the picture sinks, which see the acknowledgement
        }
        emit_status(CommandApplied{c->command}, e.connection);
    }
}

void SessionCore::fit_pending_tool_points(const Frame& frame) {
    if (!pending_tool_points_) return;
    const ToolPointsMessage t = std::move(*pending_tool_points_);
    pending_tool_points_.reset();
    try {
        const DepthCorrectionFit fit = pipeline_.fit_correction(frame, t.points_mm, t.frame);
        pipeline_.request_registration();  // the corrected surface registers better
        emit_status(CorrectionApplied{fit.tool_points, fit.paired, fit.before.median_mm(), fit.after.median_mm(),
                                      fit.reduction, fit.correction.T_corrected_measured.translation(),
                                      rotation_angle_deg(fit.correction.T_corrected_measured.linear()),
                                      fit.correction.range_offset_mm, fit.correction.incidence_mm},
                    connection_);
    } catch (const std::invalid_argument& e) {
        emit_status(CorrectionFailed{e.what()}, connection_);
    }
}

bool SessionCore::process_frame(SourceFrame&& in, bool process, bool catch_up) {
    SessionFrame out;
    out.received = in.received;
    out.connection = in.connection;
    out.catch_up = catch_up;
    out.T_camera_model_truth = in.T_camera_model_truth;
    auto frame = std::make_shared<Frame>(std::move(in.frame));
    out.frame = frame;
    out.camera = pipeline_.camera_ptr();
    out.T_rig_camera = pipeline_.T_rig_camera();
    out.region = pipeline_.region();
    out.region_frame = pipeline_.region_frame();
    defer_status_ = true;
    try {
        if (process) run_pipeline(out, *frame, in.connection);
    } catch (...) {
        // The frame is still recorded (as not processed), and what it said so far goes out.
        out.result.reset();
        finish_frame(out, false);
        throw;
    }
    const bool registered = out.result && out.result->registered && out.result->pose_valid;
    finish_frame(out, process);
    return registered;
}

void SessionCore::finish_frame(const SessionFrame& out, bool processed) {
    if (!processed || !out.result) {
        std::lock_guard lock(counts_mutex_);
        ++counts_.frames_dropped;
        ++lifetime_.frames_dropped;
    }
    for (auto& s : sinks_) s->push(out, blocking_);
    defer_status_ = false;
    std::vector<std::pair<StatusEvent, std::uint64_t>> deferred;
    deferred.swap(deferred_);
    for (auto& [event, connection] : deferred) emit_status(std::move(event), connection);
}

void SessionCore::run_pipeline(SessionFrame& out, const Frame& frame, std::uint64_t connection) {
    check_ticks(frame, connection);
    fit_pending_tool_points(frame);  // before the frame, so it registers on the corrected surface
    out.result = pipeline_.process(frame);
    // Where the correction stood for this frame: its region moves with the anatomy.
    out.correction =
        pipeline_.correction_at(out.result->pose_valid ? std::optional<Pose>(out.result->T_camera_model) : std::nullopt);
    out.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - out.received).count();
    const FrameResult& r = *out.result;
    {
        std::lock_guard lock(counts_mutex_);
        for (SessionCounts* c : {&counts_, &lifetime_}) {
            ++c->frames_processed;
            c->catch_up_frames += out.catch_up;
            c->state = r.state;
            c->rmse_mm = r.rmse_mm;
        }
        if (!out.catch_up && !r.registered) latency_window_ms_.push_back(out.latency_ms);
    }
    if (r.registered && r.pose_valid) emit_status(Registered{r.registration_ms, r.frame_sequence, r.rmse_mm}, connection);
    // Against what the users were last told, not the pipeline's own state: a paused session's
    // frames say LOST while the pipeline keeps its track, and that is one change, not one per frame.
    if (r.state != reported_state_) {
        emit_status(StateChanged{reported_state_, r.state, r.reason, r.frame_sequence, r.host_ticks}, connection);
        reported_state_ = r.state;
    }
}

void SessionCore::check_ticks(const Frame& frame, std::uint64_t connection) {
    // The tracker measures motion per second of host time: a clock that stands still or runs
    // backwards makes every step look infinitely fast (pose_jump). Said once per session.
    if (last_ticks_ && frame.host_ticks <= *last_ticks_ && !ticks_warned_) {
        ticks_warned_ = true;
        emit_status(SessionError{"frame " + std::to_string(frame.sequence) + ": host_ticks " + std::to_string(frame.host_ticks) +
                                 " do not increase (the last frame had " + std::to_string(*last_ticks_) +
                                 "); poses will be refused as pose_jump until the headset's clock runs forward"},
                    connection);
    }
    last_ticks_ = frame.host_ticks;
}

void SessionCore::status_tick(bool live) {
    if (!live || seconds_since(last_tick_) < params_.status_interval_s) return;
    const double dt = seconds_since(last_tick_);
    last_tick_ = Clock::now();
    StatusTick t;
    {
        std::lock_guard lock(counts_mutex_);
        t.state = counts_.state;
        t.rmse_mm = counts_.rmse_mm;
        t.frames_received = counts_.frames_received;
        t.frames_processed = counts_.frames_processed;
        t.frames_dropped = counts_.frames_dropped;
        t.frames_overflowed = counts_.frames_overflowed;
        t.input_fps = static_cast<double>(counts_.frames_received - received_at_tick_) / dt;
        t.processed_fps = static_cast<double>(counts_.frames_processed - processed_at_tick_) / dt;
        received_at_tick_ = counts_.frames_received;
        processed_at_tick_ = counts_.frames_processed;
        t.latency_ms_median = median(std::move(latency_window_ms_));
        latency_window_ms_.clear();
    }
    t.camera = camera_source_;
    t.warning = camera_warning_;
    t.correction_refused = pipeline_.correction_refused().value_or("");
    if (connection_ != 0) emit_status(t, connection_);
}

void SessionCore::run(FrameSource& source) {
    // Whatever ends the loop — the source's end or an exception — the sinks are drained and
    // closed: the recording is closed intact.
    struct CloseSinks {
        SessionCore& core;
        ~CloseSinks() {
            core.drain_sinks();
            for (auto& s : core.sinks_) s->close();
        }
    } close_sinks{*this};
    loop(source);
}

void SessionCore::loop(FrameSource& source) {
    const bool live = source.live();
    blocking_ = !live;
    // After a registration, the frames that queued meanwhile are tracked in order (not just
    // the newest), until the queue is back to one frame at a time.
    bool catch_up = false;
    const auto tick = std::chrono::milliseconds(static_cast<int>(std::max(0.01, params_.status_interval_s) * 1000 / 4));
    while (true) {
        SourceBatch batch = source.take(tick);
        std::size_t frames_in_batch = 0, newest = batch.items.size();
        for (std::size_t i = 0; i < batch.items.size(); ++i)
            if (std::holds_alternative<SourceFrame>(batch.items[i])) {
                ++frames_in_batch;
                newest = i;
            }
        {
            std::lock_guard lock(counts_mutex_);
            for (SessionCounts* c : {&counts_, &lifetime_}) {
                c->frames_overflowed += batch.overflowed;
                c->frames_received += batch.overflowed;
            }
        }
        bool batch_catch_up = live && catch_up;
        if (live) catch_up = false;
        for (std::size_t i = 0; i < batch.items.size(); ++i) {
            auto& item = batch.items[i];
            const std::uint64_t connection = std::visit([](const auto& x) { return x.connection; }, item);
            try {
                if (auto* e = std::get_if<SourceEvent>(&item)) {
                    if (std::holds_alternative<SessionStart>(e->event)) catch_up = batch_catch_up = false;
                    apply(*e);
                    continue;
                }
                auto& f = std::get<SourceFrame>(item);
                {
                    std::lock_guard lock(counts_mutex_);
                    ++counts_.frames_received;
                    ++lifetime_.frames_received;
                }
                const bool process = !batch.draining && !f.dropped_at_source && (!live || batch_catch_up || i == newest);
                const bool registered = process_frame(std::move(f), process, batch_catch_up);
                if (live && process) catch_up = registered;
                if (live && batch_catch_up && frames_in_batch > 1 && !batch.draining) catch_up = true;
            } catch (const std::exception& ex) {
                // A frame or event the pipeline cannot handle is reported; the session goes on.
                emit_status(SessionError{ex.what()}, connection);
            }
            deliver_reported();
        }
        // After the batch: a SessionStart in it would otherwise wipe a region a viewer just set.
        apply_submitted();
        deliver_reported();
        status_tick(live);
        if (batch.ended) break;
    }
    deliver_reported();
}

}  // namespace easyreg::session
