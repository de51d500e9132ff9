#include "easyreg/net/protocol.hpp"

#include <cmath>
#include <cstring>

#include "easyreg/io/byte_io.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/core/camera_check.hpp"

namespace easyreg::net {
namespace {

constexpr std::uint8_t kMagic[4] = {'E', 'Z', 'R', 'G'};
constexpr std::uint8_t kHelloHasCamera = 1u << 0;
constexpr std::uint8_t kHelloHasRigCamera = 1u << 1;
constexpr std::uint8_t kHelloViewer = 1u << 2;
constexpr std::uint16_t kWelcomeViewer = 1u << 0;
constexpr std::uint8_t kFrameHasRigPose = 1u << 0;
constexpr std::uint32_t kMaxCameraBlock = 4u * 1024 * 1024;
constexpr std::size_t kFrameFixedBytes = 24 + 96;

using detail::ByteReader;
using detail::ByteWriter;

[[noreturn]] void malformed(const std::string& what) { throw ProtocolError(ErrorCode::malformed, what); }

void put_string(ByteWriter& w, const std::string& s) {
    const std::size_t n = std::min(s.size(), kMaxTextBytes);
    w.put(static_cast<std::uint16_t>(n));
    w.put_bytes(s.data(), n);
}

std::string get_string(ByteReader& r, const char* what) {
    const auto n = r.get<std::uint16_t>(what);
    if (n > kMaxTextBytes) malformed(std::string(what) + " is " + std::to_string(n) + " bytes (at most 1024)");
    std::string s(n, '\0');
    r.get_bytes(s.data(), n, what);
    return s;
}

// Poses travel as rows 0-2 of the 4x4 matrix (12 f64, row-major, mm), as in recordings.
void put_pose(ByteWriter& w, const Pose& T) { detail::put_pose_rows(w, T); }

/// A pose from the wire must be rigid: anything else would be applied to the anatomy as is.
Pose get_pose(ByteReader& r, const char* what) {
    const Pose T = detail::get_pose_rows(r, what);
    if (!T.matrix().allFinite()) malformed(std::string(what) + " has non-finite entries");
    const Eigen::Matrix3d RtR = T.linear().transpose() * T.linear();
    if ((RtR - Eigen::Matrix3d::Identity()).norm() > 1e-3 || T.linear().determinant() < 0.0)
        malformed(std::string(what) + " is not a rigid transform (its rotation part is not orthonormal)");
    return T;
}

Vec3 get_vec3(ByteReader& r, const char* what) {
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = r.get<double>(what);
    if (!v.allFinite()) malformed(std::string(what) + " is not finite");
    return v;
}

void put_vec3(ByteWriter& w, const Vec3& v) {
    for (int i = 0; i < 3; ++i) w.put(v[i]);
}

void put_vec3f(ByteWriter& w, const Eigen::Vector3f& v) {
    for (int i = 0; i < 3; ++i) w.put(v[i]);
}

Eigen::Vector3f get_vec3f(ByteReader& r, const char* what) {
    Eigen::Vector3f v;
    for (int i = 0; i < 3; ++i) v[i] = r.get<float>(what);
    return v;
}

// ---- payload writers -----------------------------------------------------------------------

void write(ByteWriter& w, const Hello& m) {
    put_string(w, m.token);
    put_string(w, m.device);
    put_string(w, m.app);
    const bool has_camera = m.camera || !m.camera_block.empty();
    w.put(static_cast<std::uint8_t>((has_camera ? kHelloHasCamera : 0) | (m.T_rig_camera ? kHelloHasRigCamera : 0) |
                                    (m.viewer ? kHelloViewer : 0)));
    if (m.camera || !m.camera_block.empty()) {
        const auto block = m.camera ? serialize_camera(*m.camera) : m.camera_block;
        w.put(static_cast<std::uint32_t>(block.size()));
        w.put_bytes(block.data(), block.size());
    }
    if (m.T_rig_camera) put_pose(w, *m.T_rig_camera);
}

void write(ByteWriter& w, const FrameMessage& m) {
    const Frame& f = m.frame;
    if (!f.consistent()) throw std::invalid_argument("FRAME: image arrays do not match width x height");
    w.put(f.sequence);
    w.put(f.host_ticks);
    w.put(static_cast<std::uint8_t>(f.T_world_rig ? kFrameHasRigPose : 0));
    const std::uint8_t reserved[3] = {0, 0, 0};
    w.put_bytes(reserved, 3);
    w.put(static_cast<std::uint16_t>(f.width));
    w.put(static_cast<std::uint16_t>(f.height));
    put_pose(w, f.T_world_rig.value_or(Pose::Identity()));
    w.put_bytes(f.depth_mm.data(), f.depth_mm.size() * 2);
    w.put_bytes(f.active_brightness.data(), f.active_brightness.size() * 2);
}

void write(ByteWriter& w, const RoiMessage& m) {
    const std::uint8_t shape = static_cast<std::uint8_t>(m.region.index());
    w.put(shape);
    w.put(static_cast<std::uint8_t>(m.frame));
    w.put(std::uint16_t{0});
    if (const auto* s = std::get_if<SphereRegion>(&m.region)) {
        put_vec3(w, s->center_mm);
        w.put(s->radius_mm);
    } else if (const auto* b = std::get_if<BoxRegion>(&m.region)) {
        put_pose(w, b->T_frame_box);
        put_vec3(w, b->half_extent_mm);
    }
}

void write(ByteWriter& w, const ToolPointsMessage& m) {
    w.put(static_cast<std::uint8_t>(m.frame));
    const std::uint8_t reserved[3] = {0, 0, 0};
    w.put_bytes(reserved, 3);
    w.put(static_cast<std::uint32_t>(m.points_mm.size()));
    for (const auto& p : m.points_mm) put_vec3(w, p);
}

void write(ByteWriter& w, const CommandMessage& m) { w.put(static_cast<std::uint32_t>(m.command)); }
void write(ByteWriter& w, const Ping& m) { w.put(m.client_ticks); }

void write(ByteWriter& w, const Welcome& m) {
    w.put(kProtocolVersion);
    w.put(static_cast<std::uint16_t>(m.viewer ? kWelcomeViewer : 0));
    put_string(w, m.server);
    put_string(w, m.model);
    w.put(m.model_points);
}

void write(ByteWriter& w, const ErrorMessage& m) {
    w.put(static_cast<std::uint16_t>(m.code));
    put_string(w, m.text);
}

void write(ByteWriter& w, const PoseMessage& m) {
    w.put(m.frame_sequence);
    w.put(m.host_ticks);
    w.put(static_cast<std::uint8_t>(m.state));
    w.put(static_cast<std::uint8_t>(m.reason));
    w.put(m.flags);
    w.put(std::uint32_t{0});
    put_pose(w, m.T_camera_model);
    put_pose(w, m.T_world_model);
    w.put(m.rmse_mm);
    w.put(m.inlier_fraction);
    w.put(m.latency_ms);
    w.put(m.scene_points);
    put_vec3f(w, m.linear_velocity_mm_s);
    put_vec3f(w, m.angular_velocity_deg_s);
}

void write(ByteWriter& w, const StatusMessage& m) {
    w.put(static_cast<std::uint32_t>(m.json.size()));
    w.put_bytes(m.json.data(), m.json.size());
}

void write(ByteWriter& w, const Pong& m) {
    w.put(m.client_ticks);
    w.put(m.server_ticks);
}

// ---- payload readers -----------------------------------------------------------------------

Hello read_hello(ByteReader& r) {
    Hello m;
    m.token = get_string(r, "HELLO token");
    m.device = get_string(r, "HELLO device");
    m.app = get_string(r, "HELLO app");
    const auto flags = r.get<std::uint8_t>("HELLO flags");
    if (flags & ~(kHelloHasCamera | kHelloHasRigCamera | kHelloViewer)) malformed("HELLO flags has unknown bits");
    m.viewer = (flags & kHelloViewer) != 0;
    // A viewer streams no frames, so a camera or T_rig_camera from it is a client bug.
    if (m.viewer && (flags & (kHelloHasCamera | kHelloHasRigCamera)))
        malformed("HELLO: a viewer (flags bit 2) sends no camera block and no T_rig_camera");
    if (flags & kHelloHasCamera) {
        const auto n = r.get<std::uint32_t>("HELLO camera block length");
        if (n > kMaxCameraBlock || n > r.remaining()) malformed("HELLO camera block length " + std::to_string(n) + " exceeds the message");
        std::vector<std::uint8_t> block(n);
        r.get_bytes(block.data(), n, "HELLO camera block");
        // Check the block's own size fields before the camera models allocate per pixel.
        if (n < 5) malformed("HELLO camera block of " + std::to_string(n) + " bytes");
        std::uint16_t w = 0, h = 0;
        std::memcpy(&w, block.data() + 1, 2);
        std::memcpy(&h, block.data() + 3, 2);
        if (w < 2 || h < 2 || w > kMaxFrameSide || h > kMaxFrameSide)
            malformed("HELLO camera of " + std::to_string(w) + "x" + std::to_string(h) + " pixels (each side 2 to 1024)");
        if (block[0] == 1 && n != 5 + 12ull * w * h)
            malformed("HELLO unit-ray table of " + std::to_string(w) + "x" + std::to_string(h) + " needs " +
                      std::to_string(5 + 12ull * w * h) + " bytes, the block has " + std::to_string(n));
        m.camera_block = std::move(block);  // built after the token is checked (build_hello_camera)
    }
    if (flags & kHelloHasRigCamera) m.T_rig_camera = get_pose(r, "HELLO T_rig_camera");
    return m;
}

FrameMessage read_frame(ByteReader& r) {
    FrameMessage m;
    Frame& f = m.frame;
    f.sequence = r.get<std::uint64_t>("FRAME sequence");
    f.host_ticks = r.get<std::int64_t>("FRAME host ticks");
    const auto flags = r.get<std::uint8_t>("FRAME flags");
    std::uint8_t reserved[3];
    r.get_bytes(reserved, 3, "FRAME reserved");
    f.width = r.get<std::uint16_t>("FRAME width");
    f.height = r.get<std::uint16_t>("FRAME height");
    if (f.width < 1 || f.height < 1 || f.width > kMaxFrameSide || f.height > kMaxFrameSide)
        malformed("FRAME size " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                  " (each side 1 to 1024)");
    const Pose T = get_pose(r, "FRAME T_world_rig");
    if (flags & kFrameHasRigPose) f.T_world_rig = T;
    const std::size_t n = f.pixel_count();
    if (r.remaining() != 4 * n)
        malformed("FRAME " + std::to_string(f.width) + "x" + std::to_string(f.height) + " needs " +
                  std::to_string(4 * n) + " image bytes, the message has " + std::to_string(r.remaining()));
    f.depth_mm.resize(n);
    f.active_brightness.resize(n);
    r.get_bytes(f.depth_mm.data(), 2 * n, "FRAME depth");
    r.get_bytes(f.active_brightness.data(), 2 * n, "FRAME active brightness");
    return m;
}

double get_positive(ByteReader& r, const char* what) {
    const double v = r.get<double>(what);
    if (!std::isfinite(v) || v <= 0.0) malformed(std::string(what) + " must be a positive number");
    return v;
}

RoiMessage read_roi(ByteReader& r) {
    RoiMessage m;
    const auto shape = r.get<std::uint8_t>("ROI shape");
    const auto frame = r.get<std::uint8_t>("ROI frame");
    r.get<std::uint16_t>("ROI reserved");
    if (frame > 1) malformed("ROI frame must be 0 (camera) or 1 (world)");
    m.frame = static_cast<RegionFrame>(frame);
    if (shape == 0) {
        m.region = std::monostate{};
    } else if (shape == 1) {
        SphereRegion s;
        s.center_mm = get_vec3(r, "ROI sphere centre");
        s.radius_mm = get_positive(r, "ROI sphere radius");
        m.region = s;
    } else if (shape == 2) {
        BoxRegion b;
        b.T_frame_box = get_pose(r, "ROI box pose");
        b.half_extent_mm = get_vec3(r, "ROI box half extents");
        if ((b.half_extent_mm.array() <= 0.0).any()) malformed("ROI box half extents must be positive");
        m.region = b;
    } else {
        malformed("ROI shape must be 0 (clear), 1 (sphere) or 2 (box), not " + std::to_string(shape));
    }
    return m;
}

ToolPointsMessage read_tool_points(ByteReader& r) {
    ToolPointsMessage m;
    const auto frame = r.get<std::uint8_t>("TOOL_POINTS frame");
    if (frame > 1) malformed("TOOL_POINTS frame must be 0 (camera) or 1 (world)");
    m.frame = static_cast<RegionFrame>(frame);
    std::uint8_t reserved[3];
    r.get_bytes(reserved, 3, "TOOL_POINTS reserved");
    const auto n = r.get<std::uint32_t>("TOOL_POINTS count");
    if (n > kMaxToolPoints) malformed("TOOL_POINTS count " + std::to_string(n) + " (at most 10000)");
    if (r.remaining() != 24ull * n) malformed("TOOL_POINTS count " + std::to_string(n) + " does not match the message size");
    m.points_mm.reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) m.points_mm.push_back(get_vec3(r, "TOOL_POINTS point"));
    return m;
}

CommandMessage read_command(ByteReader& r) {
    const auto c = r.get<std::uint32_t>("COMMAND code");
    if (c < 1 || c > 5) malformed("COMMAND code " + std::to_string(c) + " (1 register, 2 reset, 3 pause, 4 resume, 5 snapshot)");
    return {static_cast<Command>(c)};
}

Welcome read_welcome(ByteReader& r) {
    Welcome m;
    const auto version = r.get<std::uint16_t>("WELCOME version");
    if (version != kProtocolVersion) throw ProtocolError(ErrorCode::unsupported_version, "WELCOME: server speaks version " + std::to_string(version));
    m.viewer = (r.get<std::uint16_t>("WELCOME flags") & kWelcomeViewer) != 0;
    m.server = get_string(r, "WELCOME server");
    m.model = get_string(r, "WELCOME model");
    m.model_points = r.get<std::uint32_t>("WELCOME model points");
    return m;
}

PoseMessage read_pose(ByteReader& r) {
    PoseMessage m;
    m.frame_sequence = r.get<std::uint64_t>("POSE frame sequence");
    m.host_ticks = r.get<std::int64_t>("POSE host ticks");
    const auto state = r.get<std::uint8_t>("POSE state");
    if (state > 2) malformed("POSE state " + std::to_string(state));
    m.state = static_cast<TrackingState>(state);
    m.reason = static_cast<PoseReason>(r.get<std::uint8_t>("POSE reason"));
    m.flags = r.get<std::uint16_t>("POSE flags");
    r.get<std::uint32_t>("POSE reserved");
    m.T_camera_model = get_pose(r, "POSE T_camera_model");
    m.T_world_model = get_pose(r, "POSE T_world_model");
    m.rmse_mm = r.get<float>("POSE rmse");
    m.inlier_fraction = r.get<float>("POSE inlier fraction");
    m.latency_ms = r.get<float>("POSE latency");
    m.scene_points = r.get<std::uint32_t>("POSE scene points");
    m.linear_velocity_mm_s = get_vec3f(r, "POSE linear velocity");
    m.angular_velocity_deg_s = get_vec3f(r, "POSE angular velocity");
    return m;
}

StatusMessage read_status(ByteReader& r) {
    const auto n = r.get<std::uint32_t>("STATUS length");
    if (n != r.remaining()) malformed("STATUS length does not match the message size");
    StatusMessage m;
    m.json.resize(n);
    r.get_bytes(m.json.data(), n, "STATUS text");
    return m;
}

Message read_payload(MessageType type, ByteReader& r) {
    switch (type) {
        case MessageType::hello: return read_hello(r);
        case MessageType::frame: return read_frame(r);
        case MessageType::roi: return read_roi(r);
        case MessageType::tool_points: return read_tool_points(r);
        case MessageType::command: return read_command(r);
        case MessageType::ping: return Ping{r.get<std::int64_t>("PING ticks")};
        case MessageType::welcome: return read_welcome(r);
        case MessageType::error: {
            ErrorMessage m;
            m.code = static_cast<ErrorCode>(r.get<std::uint16_t>("ERROR code"));
            m.text = get_string(r, "ERROR text");
            return m;
        }
        case MessageType::pose: return read_pose(r);
        case MessageType::status: return read_status(r);
        case MessageType::pong: {
            Pong m;
            m.client_ticks = r.get<std::int64_t>("PONG client ticks");
            m.server_ticks = r.get<std::int64_t>("PONG server ticks");
            return m;
        }
    }
    throw ProtocolError(ErrorCode::unknown_type, "unknown message type");
}

bool known_type(std::uint16_t t) {
    return (t >= 0x01 && t <= 0x06) || (t >= 0x41 && t <= 0x45);
}

}  // namespace

std::uint32_t max_payload_bytes(MessageType type) {
    switch (type) {
        case MessageType::hello: return 3 * (2 + kMaxTextBytes) + 1 + 4 + kMaxCameraBlock + 96;
        case MessageType::frame: return kFrameFixedBytes + 4u * kMaxFrameSide * kMaxFrameSide;
        case MessageType::roi: return 4 + 96 + 24;
        case MessageType::tool_points: return 8 + 24 * kMaxToolPoints;
        case MessageType::command: return 4;
        case MessageType::ping: return 8;
        case MessageType::welcome: return 4 + 2 * (2 + kMaxTextBytes) + 4;
        case MessageType::error: return 2 + 2 + kMaxTextBytes;
        case MessageType::pose: return 24 + 4 + 192 + 16 + 24;
        case MessageType::status: return 4 + 64 * 1024;
        case MessageType::pong: return 16;
    }
    return 0;
}

const char* message_type_name(MessageType type) {
    switch (type) {
        case MessageType::hello: return "HELLO";
        case MessageType::frame: return "FRAME";
        case MessageType::roi: return "ROI";
        case MessageType::tool_points: return "TOOL_POINTS";
        case MessageType::command: return "COMMAND";
        case MessageType::ping: return "PING";
        case MessageType::welcome: return "WELCOME";
        case MessageType::error: return "ERROR";
        case MessageType::pose: return "POSE";
        case MessageType::status: return "STATUS";
        case MessageType::pong: return "PONG";
    }
    return "?";
}

const char* error_code_name(ErrorCode code) {
    switch (code) {
        case ErrorCode::bad_magic: return "bad_magic";
        case ErrorCode::unsupported_version: return "unsupported_version";
        case ErrorCode::too_large: return "too_large";
        case ErrorCode::malformed: return "malformed";
        case ErrorCode::unknown_type: return "unknown_type";
        case ErrorCode::auth_failed: return "auth_failed";
        case ErrorCode::busy: return "busy";
        case ErrorCode::timeout: return "timeout";
        case ErrorCode::unexpected_message: return "unexpected_message";
        case ErrorCode::no_camera: return "no_camera";
        case ErrorCode::bad_frame: return "bad_frame";
        case ErrorCode::internal: return "internal";
        case ErrorCode::shutting_down: return "shutting_down";
        case ErrorCode::bad_camera: return "bad_camera";
        case ErrorCode::superseded: return "superseded";
    }
    return "unknown";
}

std::shared_ptr<const CameraModel> build_hello_camera(const std::vector<std::uint8_t>& block) {
    std::shared_ptr<const CameraModel> camera;
    try {
        std::size_t used = 0;
        camera = deserialize_camera(block.data(), block.size(), "HELLO camera block", &used);
        if (used != block.size())
            throw ProtocolError(ErrorCode::bad_camera, "HELLO camera block has " + std::to_string(block.size() - used) + " trailing bytes");
    } catch (const InputError& e) {
        throw ProtocolError(ErrorCode::bad_camera, e.what());
    } catch (const std::invalid_argument& e) {
        throw ProtocolError(ErrorCode::bad_camera, std::string("HELLO camera block: ") + e.what());
    }
    if (auto problem = camera_usability_problem(*camera)) throw ProtocolError(ErrorCode::bad_camera, "HELLO camera: " + *problem);
    return camera;
}

MessageType type_of(const Message& message) {
    static constexpr MessageType kTypes[] = {MessageType::hello,   MessageType::frame,  MessageType::roi,
                                             MessageType::tool_points, MessageType::command, MessageType::ping,
                                             MessageType::welcome, MessageType::error,  MessageType::pose,
                                             MessageType::status,  MessageType::pong};
    return kTypes[message.index()];
}

std::vector<std::uint8_t> encode(const Message& message, std::uint32_t sequence) {
    ByteWriter w;
    w.put_bytes(kMagic, 4);
    w.put(kProtocolVersion);
    w.put(static_cast<std::uint16_t>(type_of(message)));
    w.put(std::uint32_t{0});  // payload length, patched below
    w.put(sequence);
    std::visit([&](const auto& m) { write(w, m); }, message);
    auto& bytes = w.bytes();
    const auto payload = static_cast<std::uint32_t>(bytes.size() - kHeaderBytes);
    std::memcpy(bytes.data() + 8, &payload, 4);
    return std::move(bytes);
}

Header decode_header(const std::uint8_t* bytes) {
    if (std::memcmp(bytes, kMagic, 4) != 0) throw ProtocolError(ErrorCode::bad_magic, "bad magic: this is not an EasyREG protocol stream (expected \"EZRG\")");
    std::uint16_t version, type;
    std::uint32_t length, sequence;
    std::memcpy(&version, bytes + 4, 2);
    std::memcpy(&type, bytes + 6, 2);
    std::memcpy(&length, bytes + 8, 4);
    std::memcpy(&sequence, bytes + 12, 4);
    if (version != kProtocolVersion)
        throw ProtocolError(ErrorCode::unsupported_version, "protocol version " + std::to_string(version) + " (this server speaks 1)");
    if (!known_type(type)) throw ProtocolError(ErrorCode::unknown_type, "unknown message type " + std::to_string(type));
    const auto t = static_cast<MessageType>(type);
    if (length > max_payload_bytes(t))
        throw ProtocolError(ErrorCode::too_large, std::string(message_type_name(t)) + " payload of " + std::to_string(length) +
                                                      " bytes exceeds its cap of " + std::to_string(max_payload_bytes(t)));
    return {t, length, sequence};
}

Message decode_payload(const Header& header, const std::uint8_t* payload, std::size_t size) {
    ByteReader r(payload, size, message_type_name(header.type));
    try {
        Message m = read_payload(header.type, r);
        if (r.remaining() != 0)
            malformed(std::string(message_type_name(header.type)) + " has " + std::to_string(r.remaining()) + " trailing bytes");
        return m;
    } catch (const InputError& e) {  // ByteReader's truncation
        malformed(e.what());
    } catch (const std::invalid_argument& e) {  // a camera block the models refuse
        malformed(std::string(message_type_name(header.type)) + ": " + e.what());
    }
}

void StreamDecoder::feed(const std::uint8_t* data, std::size_t size) {
    if (consumed_ > 0 && consumed_ == buffer_.size()) {
        buffer_.clear();
        consumed_ = 0;
    } else if (consumed_ > (1u << 20)) {
        buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(consumed_));
        consumed_ = 0;
    }
    buffer_.insert(buffer_.end(), data, data + size);
}

std::optional<Message> StreamDecoder::next() {
    if (!header_) {
        if (pending_bytes() < kHeaderBytes) return std::nullopt;
        header_ = decode_header(buffer_.data() + consumed_);
        consumed_ += kHeaderBytes;
    }
    if (pending_bytes() < header_->payload_bytes) return std::nullopt;
    const Header h = *header_;
    header_.reset();
    const std::uint8_t* p = buffer_.data() + consumed_;
    consumed_ += h.payload_bytes;
    last_sequence_ = h.sequence;
    return decode_payload(h, p, h.payload_bytes);
}

}  // namespace easyreg::net
