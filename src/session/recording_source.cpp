#include "easyreg/session/recording_source.hpp"

#include <nlohmann/json.hpp>
#include <thread>

#include "easyreg/io/json_text.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/core/ticks.hpp"
#include "easyreg/io/json_codec.hpp"

namespace easyreg::session {

void TimestampPacer::wait(std::int64_t host_ticks) {
    if (!first_ticks_) {
        first_ticks_ = host_ticks;
        t0_ = Clock::now();
    }
    std::this_thread::sleep_until(t0_ + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(ticks_to_seconds(host_ticks - *first_ticks_))));
}

RecordingSource::RecordingSource(const std::filesystem::path& recording, RecordingSourceOptions options)
    : reader_(recording), options_(options), events_(read_events(recording)) {
    // The reader owns the camera; the pipeline shares it for as long as this source lives.
    camera_ = std::shared_ptr<const CameraModel>(&reader_.camera(), [](const CameraModel*) {});
    const auto meta = parse_json_or_discarded(reader_.metadata_json());
    if (meta.is_object() && meta.contains("T_rig_camera")) {
        try {
            T_rig_camera_ = pose_from_json(meta["T_rig_camera"], "metadata T_rig_camera");
        } catch (const std::invalid_argument& e) {
            throw InputError(recording.string() + ": " + e.what());
        }
    }
}

void PlaybackControl::play() {
    {
        std::lock_guard lock(mutex_);
        playing_ = true;
    }
    cv_.notify_all();
}

void PlaybackControl::pause() {
    std::lock_guard lock(mutex_);
    playing_ = false;
    steps_ = 0;
}

void PlaybackControl::step() {
    {
        std::lock_guard lock(mutex_);
        playing_ = false;
        ++steps_;
    }
    cv_.notify_all();
}

bool PlaybackControl::playing() const {
    std::lock_guard lock(mutex_);
    return playing_;
}

bool PlaybackControl::wait_turn(std::chrono::milliseconds timeout, bool& waited) {
    std::unique_lock lock(mutex_);
    waited = !playing_;
    if (!cv_.wait_for(lock, timeout, [&] { return playing_ || steps_ > 0; })) return false;
    if (!playing_) --steps_;
    return true;
}

SourceBatch RecordingSource::take(std::chrono::milliseconds timeout) {
    SourceBatch batch;
    if (options_.playback) {
        bool waited = false;
        if (!options_.playback->wait_turn(timeout, waited)) return batch;  // paused: nothing yet
        if (waited || !options_.playback->playing()) pacer_.restart();
    }
    auto rec = reader_.next();
    // Events before this record (or, at the end, the ones after the last record).
    for (; next_event_ < events_.size() && (!rec || events_[next_event_].before_frame <= index_); ++next_event_)
        batch.items.emplace_back(SourceEvent{events_[next_event_].event, 1});
    if (!rec) {
        batch.ended = true;
        return batch;
    }
    ++index_;
    if (options_.realtime) pacer_.wait(rec->frame.host_ticks);
    SourceFrame f;
    f.dropped_at_source = rec->server_dropped && !options_.all_frames;
    dropped_ += f.dropped_at_source;
    f.T_camera_model_truth = rec->T_camera_model_truth;
    f.frame = std::move(rec->frame);
    f.received = Clock::now();
    f.connection = 1;
    batch.items.emplace_back(std::move(f));
    return batch;
}

}  // namespace easyreg::session
