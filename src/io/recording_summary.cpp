#include "easyreg/io/recording_summary.hpp"
#include "easyreg/core/ticks.hpp"

#include <algorithm>

namespace easyreg {

RecordingSummary summarize_recording(const std::filesystem::path& path) {
    RecordingReader reader(path);
    RecordingSummary s;
    s.camera_kind = reader.camera().kind();
    s.camera_width = reader.camera().width();
    s.camera_height = reader.camera().height();
    s.metadata_json = reader.metadata_json();
    std::size_t illuminated = 0;
    for (const auto& r : reader.camera().pixel_rays()) illuminated += r.z() > 0.0f;

    std::int64_t first_ticks = 0, last_ticks = 0;
    std::uint64_t last_seq = 0;
    std::uint16_t lo = 0xffff, hi = 0;
    double valid_sum = 0, valid_lit_sum = 0, low_sum = 0;
    while (auto rec = reader.next()) {
        const Frame& f = rec->frame;
        if (s.frames == 0) first_ticks = f.host_ticks;
        else if (f.sequence > last_seq + 1) s.sequence_gaps += f.sequence - last_seq - 1;
        last_ticks = f.host_ticks;
        last_seq = f.sequence;
        const FrameStats st = frame_stats(f);
        valid_sum += static_cast<double>(st.valid) / static_cast<double>(f.pixel_count());
        if (illuminated > 0 && f.pixel_count() == reader.camera().pixel_rays().size())
            valid_lit_sum += static_cast<double>(st.valid) / static_cast<double>(illuminated);
        low_sum += static_cast<double>(st.low_signal) / static_cast<double>(f.pixel_count());
        if (st.valid > 0) {
            lo = std::min(lo, st.min_depth_mm);
            hi = std::max(hi, st.max_depth_mm);
        }
        s.frames_with_ground_truth += rec->T_camera_model_truth.has_value();
        s.frames_with_rig_pose += f.T_world_rig.has_value();
        ++s.frames;
    }
    if (s.frames > 0) {
        const double n = static_cast<double>(s.frames);
        s.valid_pixel_fraction = valid_sum / n;
        s.valid_fraction_of_illuminated = valid_lit_sum / n;
        s.low_signal_fraction = low_sum / n;
        s.duration_s = ticks_to_seconds(last_ticks - first_ticks);
        if (s.frames > 1 && s.duration_s > 0) s.fps = (n - 1.0) / s.duration_s;
    }
    if (hi > 0) {
        s.depth_min_mm = lo;
        s.depth_max_mm = hi;
    }
    s.damage = reader.damage();
    return s;
}

}  // namespace easyreg
