#include "easyreg/session/hl2ss_recording_source.hpp"

namespace easyreg::session {

Hl2ssRecordingSource::Hl2ssRecordingSource(const std::filesystem::path& recording, const std::filesystem::path& calibration_dir,
                                           bool realtime)
    : calibration_(hl2ss::load_calibration(calibration_dir)), reader_(recording), realtime_(realtime) {}

SourceBatch Hl2ssRecordingSource::take(std::chrono::milliseconds) {
    SourceBatch b;
    if (!started_) {  // the device's own table and camera-on-rig transform
        started_ = true;
        b.items.emplace_back(SourceEvent{SessionStart{calibration_.camera, calibration_.T_rig_camera, "headset", ""}, 1});
    }
    auto packet = reader_.next();
    if (!packet) {
        b.ended = b.items.empty();
        return b;
    }
    if (realtime_) pacer_.wait(packet->frame.host_ticks);
    SourceFrame f;
    f.frame = std::move(packet->frame);
    f.connection = 1;
    b.items.emplace_back(std::move(f));
    return b;
}

}  // namespace easyreg::session
