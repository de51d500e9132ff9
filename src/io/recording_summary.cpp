#include "easyreg/io/recording_summary.hpp"

#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>

#include "easyreg/core/ticks.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg {
namespace {

/// One pass over frames (`next` hands out each with whether it carries ground truth).
void accumulate(RecordingSummary& s, const CameraModel& camera,
                const std::function<std::optional<std::pair<Frame, bool>>()>& next) {
    s.camera_kind = camera.kind();
    s.camera_width = camera.width();
    s.camera_height = camera.height();
    std::size_t illuminated = 0;
    for (const auto& r : camera.pixel_rays()) illuminated += r.z() > 0.0f;
    std::int64_t first_ticks = 0, last_ticks = 0;
    std::uint64_t last_seq = 0;
    std::uint16_t lo = 0xffff, hi = 0;
    double valid_sum = 0, valid_lit_sum = 0, low_sum = 0;
    while (auto item = next()) {
        const Frame& f = item->first;
        if (s.frames == 0) first_ticks = f.host_ticks;
        else if (f.sequence > last_seq + 1) s.sequence_gaps += f.sequence - last_seq - 1;
        last_ticks = f.host_ticks;
        last_seq = f.sequence;
        const FrameStats st = frame_stats(f);
        valid_sum += static_cast<double>(st.valid) / static_cast<double>(f.pixel_count());
        if (illuminated > 0 && f.pixel_count() == camera.pixel_rays().size())
            valid_lit_sum += static_cast<double>(st.valid) / static_cast<double>(illuminated);
        low_sum += static_cast<double>(st.low_signal) / static_cast<double>(f.pixel_count());
        if (st.valid > 0) {
            lo = std::min(lo, st.min_depth_mm);
            hi = std::max(hi, st.max_depth_mm);
        }
        s.frames_with_ground_truth += item->second;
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
}

}  // namespace

RecordingSummary summarize_recording(const std::filesystem::path& path) {
    RecordingReader reader(path);
    RecordingSummary s;
    s.metadata_json = reader.metadata_json();
    accumulate(s, reader.camera(), [&]() -> std::optional<std::pair<Frame, bool>> {
        auto rec = reader.next();
        if (!rec) return std::nullopt;
        return std::make_pair(std::move(rec->frame), rec->T_camera_model_truth.has_value());
    });
    s.damage = reader.damage();
    return s;
}

RecordingSummary summarize_hl2ss_recording(const std::filesystem::path& path, const std::filesystem::path& calibration_dir) {
    const hl2ss::Calibration cal = hl2ss::load_calibration(calibration_dir);
    hl2ss::RecordingReader reader(path);
    RecordingSummary s;
    const auto& c = reader.config();
    s.metadata_json = dump_json(nlohmann::json{{"hl2ss", {{"user_data", reader.user_data()}, {"mode", c.mode}, {"divisor", c.divisor},
                                                          {"profile_z", c.profile_z}, {"profile_ab", c.profile_ab}}}});
    accumulate(s, *cal.camera, [&]() -> std::optional<std::pair<Frame, bool>> {
        auto p = reader.next();
        if (!p) return std::nullopt;
        return std::make_pair(std::move(p->frame), false);
    });
    if (reader.truncated()) {
        s.damage.truncated_tail = true;
        s.damage.tail_bytes = 0;
    }
    return s;
}

}  // namespace easyreg
