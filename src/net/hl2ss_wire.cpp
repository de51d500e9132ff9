#include "easyreg/net/hl2ss_wire.hpp"

#include <cstring>
#include <fstream>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/byte_io.hpp"

namespace easyreg::hl2ss {
namespace {

using detail::ByteWriter;

constexpr int kSide = 512;
constexpr std::size_t kPixels = static_cast<std::size_t>(kSide) * kSide;

/// A column-vector transform in mm as hl2ss's row-vector matrix in metres.
void put_row_vector_m(ByteWriter& w, const Pose& T_mm) {
    Eigen::Matrix4d M = T_mm.matrix();
    M.topRightCorner<3, 1>() /= 1000.0;
    const Eigen::Matrix4d R = M.transpose();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) w.put<float>(static_cast<float>(R(r, c)));
}

void write_floats(const std::filesystem::path& file, const float* data, std::size_t count) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(count * sizeof(float)));
    if (!out) throw OutputError(file.string() + ": cannot write");
}

}  // namespace

StreamConfig lossless_config(int divisor, int mode) {
    StreamConfig c;
    c.mode = static_cast<std::uint8_t>(mode);
    c.divisor = static_cast<std::uint8_t>(divisor);
    c.profile_z = 0;
    c.profile_ab = 255;
    c.level = 255;
    c.bitrate = kRawSameBitrate;
    c.options = {{10, 1}};
    return c;
}

std::vector<std::uint8_t> config_bytes(const StreamConfig& c) {
    ByteWriter w;
    w.put<std::uint8_t>(c.mode);
    w.put<std::uint8_t>(c.divisor);
    w.put<std::uint8_t>(c.profile_z);
    w.put<std::uint8_t>(c.profile_ab);
    w.put<std::uint8_t>(c.level);
    w.put<std::uint32_t>(c.bitrate);
    w.put<std::uint8_t>(static_cast<std::uint8_t>(c.options.size()));
    for (const auto& [k, v] : c.options) {
        w.put<std::uint64_t>(k);
        w.put<std::uint64_t>(v);
    }
    return w.bytes();
}

std::vector<std::uint8_t> calibration_reply(const CameraModel& camera, const Pose& T_rig_camera) {
    std::vector<float> x(kPixels, 0.0f), y(kPixels, 0.0f);
    for (int v = 0; v < kSide; ++v)
        for (int u = 0; u < kSide; ++u)
            if (const auto r = camera.ray(u, v); r && r->z() > 0) {
                x[static_cast<std::size_t>(v) * kSide + u] = static_cast<float>(r->x() / r->z());
                y[static_cast<std::size_t>(v) * kSide + u] = static_cast<float>(r->y() / r->z());
            }
    ByteWriter w;
    w.put_bytes(x.data(), kPixels * 4);
    w.put_bytes(y.data(), kPixels * 4);
    put_row_vector_m(w, T_rig_camera.inverse());  // extrinsics: rig -> camera
    w.put<float>(1000.0f);
    w.put<float>(1055.0f);
    const std::vector<float> none(kPixels, -1.0f);
    w.put_bytes(none.data(), kPixels * 4);
    w.put_bytes(none.data(), kPixels * 4);
    for (int i = 0; i < 4; ++i) w.put<float>(0.0f);
    return w.bytes();
}

Calibration save_and_load_calibration(const std::vector<std::uint8_t>& reply, const std::filesystem::path& dir) {
    if (reply.size() != kCalibrationBytes)
        throw InputError("hl2ss calibration reply of " + std::to_string(reply.size()) + " bytes; expected " +
                         std::to_string(kCalibrationBytes));
    std::vector<float> f(kCalibrationBytes / 4);
    std::memcpy(f.data(), reply.data(), reply.size());
    const float* uv2x = f.data();
    const float* uv2y = uv2x + kPixels;
    const float* E = uv2y + kPixels;
    const float* scale = E + 16;
    const float* alias = scale + 1;
    const float* mapx = alias + 1;
    const float* mapy = mapx + kPixels;
    const float* K = mapy + kPixels;
    const auto out = dir / "rm_depth_ahat";
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) throw OutputError(out.string() + ": cannot create (" + ec.message() + ")");
    std::vector<float> interleaved(2 * kPixels);
    for (std::size_t i = 0; i < kPixels; ++i) interleaved[2 * i] = uv2x[i], interleaved[2 * i + 1] = uv2y[i];
    write_floats(out / "uv2xy.bin", interleaved.data(), interleaved.size());
    write_floats(out / "extrinsics.bin", E, 16);
    write_floats(out / "scale.bin", scale, 1);
    write_floats(out / "alias.bin", alias, 1);
    for (std::size_t i = 0; i < kPixels; ++i) interleaved[2 * i] = mapx[i], interleaved[2 * i + 1] = mapy[i];
    write_floats(out / "undistort_map.bin", interleaved.data(), interleaved.size());
    const float intrinsics[16] = {K[0], 0, 0, 0, 0, K[1], 0, 0, K[2], K[3], 1, 0, 0, 0, 0, 1};  // as hl2ss's client builds it
    write_floats(out / "intrinsics.bin", intrinsics, 16);
    return load_calibration(dir);
}

std::vector<std::uint8_t> packet_bytes(const Frame& frame, std::uint64_t sensor_ticks, bool with_pose) {
    ByteWriter w;
    w.put<std::uint64_t>(static_cast<std::uint64_t>(frame.host_ticks));
    w.put<std::uint32_t>(static_cast<std::uint32_t>(kLosslessPayloadBytes));
    w.put<std::uint32_t>(0);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(4 * kPixels));
    std::vector<std::uint16_t> depth = frame.depth_mm;
    for (auto& d : depth)
        if (d >= depth_code::kInvalidMin) d = 0;  // RM_ZHT_MASK: the server zeroes them
    w.put_bytes(depth.data(), 2 * kPixels);
    w.put_bytes(frame.active_brightness.data(), 2 * kPixels);
    w.put<std::uint64_t>(sensor_ticks);
    if (with_pose) {
        if (frame.T_world_rig) put_row_vector_m(w, *frame.T_world_rig);
        else
            for (int i = 0; i < 16; ++i) w.put<float>(0.0f);
    }
    return w.bytes();
}

}  // namespace easyreg::hl2ss
