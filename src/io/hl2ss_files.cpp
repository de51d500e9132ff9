#include "easyreg/io/hl2ss_files.hpp"

#include <array>
#include <cmath>
#include <cstring>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/byte_io.hpp"
#include "easyreg/io/file_util.hpp"

namespace easyreg::hl2ss {
namespace {

using detail::ByteReader;

constexpr int kSide = 512;
constexpr std::size_t kPixels = static_cast<std::size_t>(kSide) * kSide;
constexpr std::size_t kRawPayload = 8 + 2 * 2 * kPixels + 8;  // sizes, depth, AB, sensor ticks

std::vector<float> read_floats(const std::filesystem::path& file, std::size_t count) {
    const auto bytes = read_file_bytes(file);
    if (bytes.size() != count * sizeof(float))
        throw InputError(file.string() + ": " + std::to_string(bytes.size()) + " bytes, expected " +
                         std::to_string(count * sizeof(float)) + " (" + std::to_string(count) + " float32)");
    std::vector<float> v(count);
    std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
}

/// hl2ss's row-vector matrix (p_row · M) as the column-vector transform it stands for.
Eigen::Matrix4d column_form(const float* m16) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) M(r, c) = m16[r * 4 + c];
    return M.transpose();
}

Pose rigid_in_mm(const Eigen::Matrix4d& T_m, const std::string& what) {
    const Eigen::Matrix3d R = T_m.topLeftCorner<3, 3>();
    if (!T_m.allFinite() || (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
        throw InputError(what + " is not a rigid transform");
    Pose T = Pose::Identity();
    T.linear() = R;
    T.translation() = T_m.topRightCorner<3, 1>() * 1000.0;
    return T;
}

}  // namespace

Calibration load_calibration(const std::filesystem::path& dir_in) {
    std::filesystem::path dir = dir_in;
    if (std::filesystem::is_directory(dir / "rm_depth_ahat")) dir /= "rm_depth_ahat";
    if (!std::filesystem::exists(dir / "uv2xy.bin"))
        throw InputError(dir_in.string() + ": no hl2ss AHAT calibration (rm_depth_ahat/uv2xy.bin) there");
    const auto uv2xy = read_floats(dir / "uv2xy.bin", 2 * kPixels);
    std::vector<Eigen::Vector3f> rays(kPixels, Eigen::Vector3f::Zero());
    for (std::size_t i = 0; i < kPixels; ++i) {
        const float x = uv2xy[2 * i], y = uv2xy[2 * i + 1];
        if (!std::isfinite(x) || !std::isfinite(y) || (x == 0.0f && y == 0.0f)) continue;  // no ray
        rays[i] = Eigen::Vector3f(x, y, 1.0f).normalized();
    }
    Calibration c;
    try {
        c.camera = std::make_shared<UnitRayTableCamera>(kSide, kSide, std::move(rays));
    } catch (const std::invalid_argument& e) {
        throw InputError((dir / "uv2xy.bin").string() + ": " + e.what());
    }
    const auto E = read_floats(dir / "extrinsics.bin", 16);  // rig -> camera, row-vector, metres
    const Pose T_camera_rig = rigid_in_mm(column_form(E.data()), (dir / "extrinsics.bin").string());
    c.T_rig_camera = T_camera_rig.inverse();
    if (std::filesystem::exists(dir / "scale.bin")) c.depth_scale = read_floats(dir / "scale.bin", 1)[0];
    if (std::filesystem::exists(dir / "alias.bin")) c.alias_mm = read_floats(dir / "alias.bin", 1)[0];
    if (c.depth_scale != 1000.0)
        throw InputError((dir / "scale.bin").string() + ": depth scale " + std::to_string(c.depth_scale) +
                         " units per metre; AHAT's is 1000 (mm)");
    return c;
}

std::optional<Pose> rig_pose_from_row_vector(const float* m16) {
    bool all_zero = true;
    for (int i = 0; i < 16; ++i) all_zero = all_zero && m16[i] == 0.0f;
    if (all_zero) return std::nullopt;  // the headset lost tracking for this frame
    return rigid_in_mm(column_form(m16), "the packet's rig pose");
}

AhatPacket decode_ahat_packet(std::uint64_t timestamp, const std::uint8_t* payload, std::size_t size, const float* pose,
                              const std::string& context) {
    ByteReader r(payload, size, context);
    const auto size_z = r.get<std::uint32_t>("size_z");
    const auto size_ab = r.get<std::uint32_t>("size_ab");
    if (size_z != 0 || size_ab != 4 * kPixels || size != kRawPayload)
        throw InputError(context + ": not a lossless 512x512 AHAT payload (size_z " + std::to_string(size_z) + ", size_ab " +
                         std::to_string(size_ab) + ", payload " + std::to_string(size) +
                         " bytes; expected 0, 1048576, 1048592: profile SAME + RAW)");
    AhatPacket p;
    p.frame = Frame::blank(kSide, kSide);
    r.get_bytes(p.frame.depth_mm.data(), 2 * kPixels, "depth");
    r.get_bytes(p.frame.active_brightness.data(), 2 * kPixels, "active brightness");
    p.sensor_ticks = r.get<std::uint64_t>("sensor ticks");
    p.frame.host_ticks = static_cast<std::int64_t>(timestamp);
    if (pose) p.frame.T_world_rig = rig_pose_from_row_vector(pose);
    return p;
}

bool looks_like_hl2ss_recording(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    const std::string m(magic, static_cast<std::size_t>(in.gcount()));
    return m == "HL2SSV23" || m == "V02HL2SS" || m == "X38HL2SS";
}

RecordingReader::RecordingReader(const std::filesystem::path& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw InputError(path.string() + ": cannot open");
    const std::string name = path.string();
    char magic[8] = {};
    in_.read(magic, 8);
    if (std::string(magic, 8) != "HL2SSV23") {
        const std::string m(magic, 8);
        throw InputError(name + (m == "V02HL2SS" || m == "X38HL2SS"
                                     ? ": an hl2ss recording from before 2023-08 (magic " + m + "); re-record with a current hl2ss"
                                     : ": not an hl2ss recording (no HL2SSV23 magic)"));
    }
    std::array<std::uint8_t, 6> head{};
    in_.read(reinterpret_cast<char*>(head.data()), head.size());
    ByteReader h(head.data(), in_.gcount() == 6 ? 6 : 0, name + " header");
    const auto port = h.get<std::uint16_t>("port");
    const auto user_len = h.get<std::uint32_t>("user data length");
    if (port == kLongThrowPort)
        throw InputError(name + ": an RM Depth Long Throw recording (port 3805); EasyREG reads the AHAT stream (port 3804)");
    if (port != kAhatPort) throw InputError(name + ": a recording of hl2ss port " + std::to_string(port) + ", not AHAT (3804)");
    if (user_len > (1u << 20)) throw InputError(name + ": user data of " + std::to_string(user_len) + " bytes is implausible");
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(path, ec);
    if (!ec && 14ull + user_len > file_size)  // checked before the buffer is sized from it
        throw InputError(name + ": user data claims " + std::to_string(user_len) + " bytes but the file has " +
                         std::to_string(file_size));
    user_.resize(user_len);
    in_.read(user_.data(), user_len);
    std::array<std::uint8_t, 10> cfg{};
    in_.read(reinterpret_cast<char*>(cfg.data()), cfg.size());
    if (in_.gcount() != 10) throw InputError(name + ": truncated in the stream configuration");
    ByteReader c(cfg.data(), cfg.size(), name + " configuration");
    config_.mode = c.get<std::uint8_t>("mode") & 3;
    config_.divisor = c.get<std::uint8_t>("divisor");
    config_.profile_z = c.get<std::uint8_t>("profile_z");
    config_.profile_ab = c.get<std::uint8_t>("profile_ab");
    config_.level = c.get<std::uint8_t>("level");
    config_.bitrate = c.get<std::uint32_t>("bitrate");
    const auto options = c.get<std::uint8_t>("option count");
    for (int i = 0; i < options; ++i) {
        std::array<std::uint64_t, 2> kv{};
        in_.read(reinterpret_cast<char*>(kv.data()), 16);
        if (in_.gcount() != 16) throw InputError(name + ": truncated in the stream configuration's options");
        config_.options.emplace_back(kv[0], kv[1]);
    }
    if (config_.mode > 1) throw InputError(name + ": stream mode " + std::to_string(config_.mode) + " holds no frames");
    if (!config_.lossless())
        throw InputError(name + ": profile_z " + std::to_string(config_.profile_z) + " / profile_ab " +
                         std::to_string(config_.profile_ab) +
                         " is lossy or compressed; EasyREG reads only the lossless SAME (0) + RAW (255) profile");
}

std::optional<AhatPacket> RecordingReader::next() {
    std::array<std::uint8_t, 12> head{};
    in_.read(reinterpret_cast<char*>(head.data()), head.size());
    if (in_.gcount() == 0) return std::nullopt;
    if (in_.gcount() != 12) {
        truncated_ = true;
        return std::nullopt;
    }
    ByteReader h(head.data(), head.size(), path_.string());
    const auto timestamp = h.get<std::uint64_t>("timestamp");
    const auto size = h.get<std::uint32_t>("payload size");
    if (size != kRawPayload)  // checked before any allocation
        throw InputError(path_.string() + ": packet " + std::to_string(packets_) + " claims a " + std::to_string(size) +
                         "-byte payload; a lossless AHAT payload is " + std::to_string(kRawPayload));
    std::vector<std::uint8_t>& payload = payload_;  // one buffer for the whole file
    payload.resize(size);
    std::array<float, 16> pose{};
    in_.read(reinterpret_cast<char*>(payload.data()), size);
    const bool whole_payload = static_cast<std::size_t>(in_.gcount()) == size;
    if (whole_payload && config_.mode == 1) in_.read(reinterpret_cast<char*>(pose.data()), sizeof pose);
    if (!whole_payload || (config_.mode == 1 && in_.gcount() != static_cast<std::streamsize>(sizeof pose))) {
        truncated_ = true;  // the recorder was stopped mid-packet: keep what came before
        return std::nullopt;
    }
    AhatPacket p = decode_ahat_packet(timestamp, payload.data(), payload.size(), config_.mode == 1 ? pose.data() : nullptr,
                                      path_.string() + " packet " + std::to_string(packets_));
    p.frame.sequence = packets_++;
    return p;
}

}  // namespace easyreg::hl2ss
