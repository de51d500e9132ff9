#pragma once
// hl2ss's own files, read as they are (docs/hl2ss.md; the formats are described in
// shared/docs/hl2ss-protocol.md §2 and §4 — our code, none of hl2ss's):
// - the calibration cache `…/rm_depth_ahat/{uv2xy,extrinsics,scale,alias,…}.bin` that
//   hl2ss_3dcv writes for a device, which becomes our unit-ray table and T_rig_camera;
// - the recorder's `rm_depth_ahat.bin` (magic HL2SSV23): the raw wire packets of the RM Depth
//   AHAT stream, which become Frames. Only the lossless profile (SAME + RAW) is read.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg::hl2ss {

inline constexpr std::uint16_t kAhatPort = 3804;
inline constexpr std::uint16_t kLongThrowPort = 3805;

struct Calibration {
    std::shared_ptr<const UnitRayTableCamera> camera;  ///< from uv2xy: ray (x, y, 1) normalised
    Pose T_rig_camera = Pose::Identity();  ///< mm, column vectors (from hl2ss's row-vector metres)
    double depth_scale = 1000.0;           ///< depth units per metre (scale.bin)
    double alias_mm = 1055.0;              ///< phase-wrap distance (alias.bin)
};

/// `dir` is hl2ss's calibration folder (holding `rm_depth_ahat/`) or that subfolder itself.
/// A pixel whose uv2xy is exactly (0, 0) has no ray (hl2ss sends (0, 0) where the device maps
/// none). Throws InputError naming the file and what is wrong.
[[nodiscard]] Calibration load_calibration(const std::filesystem::path& dir);

/// The AHAT stream configuration, as the client sends it (and the recorder stores it).
struct StreamConfig {
    std::uint8_t mode = 1;        ///< 0 frames, 1 frames + rig pose, 2 calibration
    std::uint8_t divisor = 1;
    std::uint8_t profile_z = 0;   ///< 0 SAME, 1 ZDEPTH
    std::uint8_t profile_ab = 255;  ///< 255 RAW, else H.26x
    std::uint8_t level = 255;
    std::uint32_t bitrate = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> options;
    [[nodiscard]] bool lossless() const { return profile_z == 0 && profile_ab == 255; }
};

/// One AHAT packet as a Frame: depth in mm along the ray (0 invalid, as hl2ss zeroes ≥ 4090),
/// active brightness, host ticks (100 ns QPC), and T_world_rig in mm when the packet carried
/// a pose that is not all zeros (all zeros: head tracking lost).
struct AhatPacket {
    Frame frame;
    std::uint64_t sensor_ticks = 0;
};

/// Decodes one packet's payload (after the 12-byte header) and pose (mode 1). `payload` must
/// be the SAME + RAW payload of a 512x512 frame; throws InputError naming `context` otherwise.
[[nodiscard]] AhatPacket decode_ahat_packet(std::uint64_t timestamp, const std::uint8_t* payload, std::size_t payload_size,
                                            const float* pose_row_vector_m, const std::string& context);

/// hl2ss's row-vector rig → world matrix in metres (16 floats, row-major) as T_world_rig in
/// mm; nullopt when all zero.
[[nodiscard]] std::optional<Pose> rig_pose_from_row_vector(const float* m16);

/// True when the file starts with an hl2ss recorder magic (any version).
[[nodiscard]] bool looks_like_hl2ss_recording(const std::filesystem::path& path);

/// The recorder's file, packet by packet. A file cut short (the recorder killed mid-packet)
/// keeps every complete packet; `truncated()` says so afterwards.
class RecordingReader {
public:
    /// Reads and checks the header; throws InputError naming the file: not hl2ss (magic), an
    /// older format, another stream than AHAT (Long Throw has port 3805), or a lossy profile.
    explicit RecordingReader(const std::filesystem::path& path);
    [[nodiscard]] std::optional<AhatPacket> next();
    [[nodiscard]] const StreamConfig& config() const { return config_; }
    [[nodiscard]] const std::string& user_data() const { return user_; }
    [[nodiscard]] bool truncated() const { return truncated_; }
    [[nodiscard]] std::uint64_t packets_read() const { return packets_; }

private:
    std::filesystem::path path_;
    std::ifstream in_;
    StreamConfig config_;
    std::string user_;
    std::vector<std::uint8_t> payload_;
    bool truncated_ = false;
    std::uint64_t packets_ = 0;
};

}  // namespace easyreg::hl2ss
