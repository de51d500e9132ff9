#pragma once
// `replay`'s frame source: an .ereg recording and its events file, item by item, as fast as
// the core takes them or paced by the frames' host timestamps. Frames the recording server
// had dropped are handed over flagged, so the core drops them too and a replay reproduces
// the served poses.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "easyreg/io/recording.hpp"
#include "easyreg/session/events_file.hpp"
#include "easyreg/session/source.hpp"

namespace easyreg::session {

/// Play, pause and single steps of a replay, from another thread (the web view's page).
class PlaybackControl {
public:
    void play();
    void pause();
    void step();  ///< one more frame, then paused
    [[nodiscard]] bool playing() const;
    /// Waits while paused, up to `timeout`: true when the next frame may go; `waited` says
    /// whether it had to wait (the pacer then starts its clock over).
    [[nodiscard]] bool wait_turn(std::chrono::milliseconds timeout, bool& waited);

private:
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    bool playing_ = true;
    int steps_ = 0;
};

struct RecordingSourceOptions {
    bool realtime = false;    ///< pace frames by their host timestamps
    bool all_frames = false;  ///< process the frames the recording server dropped too
    std::shared_ptr<PlaybackControl> playback;  ///< optional: pause/step from outside
};

class RecordingSource : public FrameSource {
public:
    /// Opens the recording and reads its events; throws InputError naming what is wrong.
    explicit RecordingSource(const std::filesystem::path& recording, RecordingSourceOptions options = {});

    [[nodiscard]] SourceBatch take(std::chrono::milliseconds timeout) override;
    [[nodiscard]] bool live() const override { return false; }

    /// The recording's camera, shared (the pipeline is built with it).
    [[nodiscard]] std::shared_ptr<const CameraModel> camera() const { return camera_; }
    /// T_rig_camera from the recording's metadata (recordings since it was stored there).
    [[nodiscard]] std::optional<Pose> T_rig_camera() const { return T_rig_camera_; }
    [[nodiscard]] const RecordingDamage& damage() const { return reader_.damage(); }
    [[nodiscard]] std::uint64_t records_read() const { return index_; }
    [[nodiscard]] std::uint64_t dropped_at_source() const { return dropped_; }

private:
    RecordingReader reader_;
    RecordingSourceOptions options_;
    std::shared_ptr<const CameraModel> camera_;
    std::optional<Pose> T_rig_camera_;
    std::vector<RecordedEvent> events_;
    std::size_t next_event_ = 0;
    std::uint64_t index_ = 0, dropped_ = 0;
    TimestampPacer pacer_;
};

}  // namespace easyreg::session
