#pragma once
// hl2ss's recorder file (`rm_depth_ahat.bin`) as a frame source: a headset session with the
// device's calibration (unit-ray table and T_rig_camera from hl2ss's calibration folder), then
// every complete packet as a frame. `replay` and `import-hl2ss` read it (docs/hl2ss.md).
#include <filesystem>

#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/session/source.hpp"

namespace easyreg::session {

class Hl2ssRecordingSource : public FrameSource {
public:
    /// Throws InputError naming the file or folder that is wrong.
    Hl2ssRecordingSource(const std::filesystem::path& recording, const std::filesystem::path& calibration_dir,
                         bool realtime = false);
    [[nodiscard]] SourceBatch take(std::chrono::milliseconds timeout) override;
    [[nodiscard]] bool live() const override { return false; }
    [[nodiscard]] const hl2ss::Calibration& calibration() const { return calibration_; }
    [[nodiscard]] const hl2ss::RecordingReader& reader() const { return reader_; }

private:
    hl2ss::Calibration calibration_;
    hl2ss::RecordingReader reader_;
    bool realtime_ = false, started_ = false;
    TimestampPacer pacer_;
};

}  // namespace easyreg::session
