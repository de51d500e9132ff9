#pragma once
// A frame source of the session core: a headset connection on our protocol, hl2ss, a
// recording, the simulator. It hands over what arrived since the last call, in order.
#include <chrono>
#include <cstdint>
#include <optional>
#include <variant>
#include <vector>

#include "easyreg/core/frame.hpp"
#include "easyreg/session/events.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::session {

struct SourceFrame {
    Frame frame;
    Clock::time_point received = Clock::now();
    std::uint64_t connection = 0;
    /// Not to be processed: the server that made this recording had dropped it (a newer
    /// frame replaced it), so a replay drops it too and reproduces the served poses.
    bool dropped_at_source = false;
    std::optional<Pose> T_camera_model_truth;
};
struct SourceEvent {
    SessionEvent event;
    std::uint64_t connection = 0;
};
using SourceItem = std::variant<SourceFrame, SourceEvent>;

struct SourceBatch {
    std::vector<SourceItem> items;
    bool ended = false;     ///< nothing more will come
    bool draining = false;  ///< shutting down: record what is queued, process none of it
    std::uint64_t overflowed = 0;  ///< frames the source lost since the last batch (a full queue)
};

/// Paces a recording by its frames' host ticks: `wait(ticks)` returns when as much wall time
/// has passed since the first frame as the recording says.
class TimestampPacer {
public:
    void wait(std::int64_t host_ticks);
    /// After a pause: the next frame plays at once and the clock counts from it.
    void restart() { first_ticks_.reset(); }

private:
    std::optional<std::int64_t> first_ticks_;
    Clock::time_point t0_;
};

class FrameSource {
public:
    virtual ~FrameSource() = default;
    /// Waits up to `timeout` for items and returns all of them (possibly none).
    [[nodiscard]] virtual SourceBatch take(std::chrono::milliseconds timeout) = 0;
    /// Live (a headset): of frames that queued up, only the newest is processed, except right
    /// after a registration, when the backlog is worked through in order. Not live (a
    /// recording): every frame not dropped at the source is processed.
    [[nodiscard]] virtual bool live() const = 0;
};

}  // namespace easyreg::session
