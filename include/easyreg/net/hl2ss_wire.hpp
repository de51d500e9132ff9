#pragma once
// hl2ss's RM Depth AHAT wire format (shared/docs/hl2ss-protocol.md §1-2), both directions:
// what a client sends and reads (serve --hl2ss) and what the headset sends (the emulator,
// simulate --serve-hl2ss). Our own code from the description; none of hl2ss's.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "easyreg/io/hl2ss_files.hpp"

namespace easyreg::hl2ss {

inline constexpr std::size_t kCalibrationBytes = 4194392;  ///< the mode-2 reply
inline constexpr std::size_t kLosslessPayloadBytes = 1048592;
inline constexpr std::uint32_t kRawSameBitrate = 2264924160u;  ///< hl2ss's default for SAME + RAW

/// The configuration bytes a client sends for `config` (10 + 16 per option).
[[nodiscard]] std::vector<std::uint8_t> config_bytes(const StreamConfig& config);
/// The lossless mode-1 configuration hl2ss's own tools send (GOP option 1).
[[nodiscard]] StreamConfig lossless_config(int divisor, int mode = 1);

/// The mode-2 reply for a camera and its T_rig_camera (the emulator's side). Pixels without a
/// ray hold (0, 0); the undistort map and intrinsics are left as "none" (-1, 0).
[[nodiscard]] std::vector<std::uint8_t> calibration_reply(const CameraModel& camera, const Pose& T_rig_camera);
/// Writes a mode-2 reply into `dir/rm_depth_ahat/` in hl2ss's cache layout and loads it.
/// Throws InputError when the reply is malformed, OutputError when the folder cannot be written.
Calibration save_and_load_calibration(const std::vector<std::uint8_t>& reply, const std::filesystem::path& dir);

/// One packet as the headset sends it: header, SAME + RAW payload (depth >= 4090 zeroed, as
/// hl2ss does), and for mode 1 the rig pose (row-vector, metres; zeros without one).
[[nodiscard]] std::vector<std::uint8_t> packet_bytes(const Frame& frame, std::uint64_t sensor_ticks, bool with_pose);

}  // namespace easyreg::hl2ss
