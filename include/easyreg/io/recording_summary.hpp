#pragma once
// What `easyreg inspect` reports about a recording.
#include <cstdint>
#include <filesystem>
#include <string>

#include "easyreg/io/recording.hpp"

namespace easyreg {

struct RecordingSummary {
    std::string camera_kind;
    int camera_width = 0, camera_height = 0;
    std::string metadata_json;
    std::size_t frames = 0;
    double duration_s = 0.0;            ///< last minus first host timestamp
    double fps = 0.0;                   ///< (frames - 1) / duration
    double valid_pixel_fraction = 0.0;  ///< valid depth pixels / all pixels, mean over frames
    double valid_fraction_of_illuminated = 0.0;  ///< ... / pixels the camera has a ray for
    double low_signal_fraction = 0.0;   ///< code 4093 / all pixels, mean over frames
    std::uint16_t depth_min_mm = 0, depth_max_mm = 0;  ///< over valid pixels of all frames
    std::size_t frames_with_ground_truth = 0;
    std::size_t frames_with_rig_pose = 0;
    std::size_t sequence_gaps = 0;      ///< frames missing between consecutive sequence numbers
    RecordingDamage damage;
};

/// Reads the whole recording once. Throws InputError when the header is unreadable.
[[nodiscard]] RecordingSummary summarize_recording(const std::filesystem::path& path);
/// The same for hl2ss's recorder file, with the device's calibration folder as its camera.
[[nodiscard]] RecordingSummary summarize_hl2ss_recording(const std::filesystem::path& path,
                                                         const std::filesystem::path& calibration_dir);

}  // namespace easyreg
