#pragma once
// EasyREG wire protocol v1 between the headset and `easyreg serve` (docs/protocol.md, byte by
// byte). Pure encoding and decoding: no sockets here, so the decoder can be fuzzed and tested
// on bytes alone.
//
// Every message is a 16-byte header — magic "EZRG", u16 version, u16 type, u32 payload length,
// u32 sequence (the sender's message counter) — then the payload, all little-endian. The
// decoder checks magic, version, type and the type's size cap from the header alone, before
// it allocates anything for the payload.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/roi.hpp"
#include "easyreg/tracking/tracking_state.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg::net {

inline constexpr std::uint16_t kProtocolVersion = 1;
inline constexpr std::size_t kHeaderBytes = 16;
inline constexpr int kMaxFrameSide = 1024;      ///< FRAME width and height cap (AHAT is 512)
inline constexpr std::size_t kMaxTextBytes = 1024;  ///< any string field
inline constexpr std::uint32_t kMaxToolPoints = 10000;

enum class MessageType : std::uint16_t {
    // headset -> server
    hello = 0x01,
    frame = 0x02,
    roi = 0x03,
    tool_points = 0x04,
    command = 0x05,
    ping = 0x06,
    // server -> headset
    welcome = 0x41,
    error = 0x42,
    pose = 0x43,
    status = 0x44,
    pong = 0x45,
};

/// Largest payload accepted for a message type; the header is refused when it promises more.
[[nodiscard]] std::uint32_t max_payload_bytes(MessageType type);
[[nodiscard]] const char* message_type_name(MessageType type);

/// ERROR codes (docs/protocol.md).
enum class ErrorCode : std::uint16_t {
    bad_magic = 1,
    unsupported_version = 2,
    too_large = 3,
    malformed = 4,
    unknown_type = 5,
    auth_failed = 6,
    busy = 7,
    timeout = 8,
    unexpected_message = 9,  ///< e.g. FRAME before HELLO, a second HELLO
    no_camera = 10,          ///< the server has no camera model and HELLO carried none
    bad_frame = 11,          ///< a FRAME whose size does not match the camera
    internal = 12,
    shutting_down = 13,
    bad_camera = 14,         ///< HELLO's camera maps no usable ray (non-finite, degenerate, mostly empty)
    superseded = 15,         ///< a new session from the same device took over this stale one
};
[[nodiscard]] const char* error_code_name(ErrorCode code);

/// A protocol violation: the message that caused it cannot be used, and the connection that
/// sent it is closed after an ERROR with this code.
class ProtocolError : public std::runtime_error {
public:
    ProtocolError(ErrorCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
    [[nodiscard]] ErrorCode code() const { return code_; }

private:
    ErrorCode code_;
};

// ---- headset -> server -----------------------------------------------------------------

struct Hello {
    std::string token;   ///< required when the server listens beyond loopback
    std::string device;  ///< e.g. "HoloLens 2 (serial …)"
    std::string app;     ///< e.g. "EasyREG Unity 1.0"
    /// The headset's own camera to send (encoding). Decoding leaves it empty and fills
    /// `camera_block` instead: building a camera costs per-pixel work, which the server does
    /// only for an authenticated peer and off its network thread (build_hello_camera).
    std::shared_ptr<const CameraModel> camera;
    std::vector<std::uint8_t> camera_block;  ///< as received, its size fields checked; empty: none sent
    std::optional<Pose> T_rig_camera;           ///< AHAT camera in the rig frame, if sent
    /// A display-only connection: it sends no frames and receives the session's POSEs and
    /// STATUS, whatever the frame source (HELLO flags bit 2).
    bool viewer = false;
};

/// One AHAT frame: Frame::sequence is the headset's frame counter, host_ticks its clock.
struct FrameMessage {
    Frame frame;
};

using easyreg::RegionFrame;

struct RoiMessage {
    Region region;  ///< monostate clears the region
    RegionFrame frame = RegionFrame::camera;
};

struct ToolPointsMessage {
    std::vector<Vec3> points_mm;
    RegionFrame frame = RegionFrame::camera;
};

/// `snapshot` asks every picture sink (serve --snapshots, the web view) for a picture of the
/// newest frame; it does not change the session.
enum class Command : std::uint32_t { register_now = 1, reset = 2, pause = 3, resume = 4, snapshot = 5 };

struct CommandMessage {
    Command command = Command::register_now;
};

struct Ping {
    std::int64_t client_ticks = 0;
};

// ---- server -> headset -----------------------------------------------------------------

struct Welcome {
    std::string server;      ///< "easyreg <version>"
    std::string model;       ///< the model file's name
    std::uint32_t model_points = 0;
    bool viewer = false;     ///< the connection was accepted as a viewer (WELCOME flags bit 0)
};

struct ErrorMessage {
    ErrorCode code = ErrorCode::internal;
    std::string text;
};

using easyreg::PoseReason;
using easyreg::TrackingState;

namespace pose_flags {
inline constexpr std::uint16_t kPoseValid = 1u << 0;    ///< T_camera_model is this frame's pose
inline constexpr std::uint16_t kWorldPose = 1u << 1;    ///< T_world_model is set
inline constexpr std::uint16_t kCatchUp = 1u << 2;      ///< frame waited while registration ran
inline constexpr std::uint16_t kVelocityValid = 1u << 3;
inline constexpr std::uint16_t kRegistered = 1u << 4;    ///< global registration ran on this frame
/// The session's last TOOL_POINTS fitted an implausible depth correction, which was refused:
/// this pose rests on depth without it (STATUS correction_refused says why).
inline constexpr std::uint16_t kCorrectionRefused = 1u << 5;
}  // namespace pose_flags

struct PoseMessage {
    std::uint64_t frame_sequence = 0;
    std::int64_t host_ticks = 0;  ///< the frame's own host ticks
    TrackingState state = TrackingState::searching;
    PoseReason reason = PoseReason::none;
    std::uint16_t flags = 0;
    Pose T_camera_model = Pose::Identity();
    Pose T_world_model = Pose::Identity();
    float rmse_mm = 0, inlier_fraction = 0, latency_ms = 0;
    std::uint32_t scene_points = 0;
    /// Velocity of T_world_model when kWorldPose is set, else of T_camera_model: the model
    /// origin's linear velocity (mm/s) and the rotation-vector rate (deg/s), both in that
    /// pose's reference frame (world or camera).
    Eigen::Vector3f linear_velocity_mm_s = Eigen::Vector3f::Zero();
    Eigen::Vector3f angular_velocity_deg_s = Eigen::Vector3f::Zero();
};

struct StatusMessage {
    std::string json;  ///< one JSON object (docs/protocol.md lists the keys)
};

struct Pong {
    std::int64_t client_ticks = 0;
    std::int64_t server_ticks = 0;  ///< server steady clock, 100 ns ticks
};

using Message = std::variant<Hello, FrameMessage, RoiMessage, ToolPointsMessage, CommandMessage, Ping,
                             Welcome, ErrorMessage, PoseMessage, StatusMessage, Pong>;

[[nodiscard]] MessageType type_of(const Message& message);

/// Builds the camera a decoded HELLO carried and checks it maps usable rays
/// (camera_usability_problem). Throws ProtocolError(bad_camera) saying what is wrong.
[[nodiscard]] std::shared_ptr<const CameraModel> build_hello_camera(const std::vector<std::uint8_t>& camera_block);

/// Header + payload, ready to send.
[[nodiscard]] std::vector<std::uint8_t> encode(const Message& message, std::uint32_t sequence);

struct Header {
    MessageType type = MessageType::ping;
    std::uint32_t payload_bytes = 0;
    std::uint32_t sequence = 0;
};

/// Checks and parses a 16-byte header. Throws ProtocolError (bad magic, version, unknown type,
/// payload above the type's cap).
[[nodiscard]] Header decode_header(const std::uint8_t* bytes);
/// Parses a payload of the header's type. Throws ProtocolError(malformed) naming the field.
[[nodiscard]] Message decode_payload(const Header& header, const std::uint8_t* payload, std::size_t size);

/// Reassembles messages from a byte stream arriving in arbitrary pieces.
class StreamDecoder {
public:
    /// Appends received bytes. At most one message's worth is buffered beyond a header.
    void feed(const std::uint8_t* data, std::size_t size);
    /// The next complete message, or nullopt when more bytes are needed. Throws ProtocolError;
    /// after a throw the stream is unusable (the connection should be closed).
    [[nodiscard]] std::optional<Message> next();
    /// Bytes of a message begun but not finished (a stalled or truncated sender).
    [[nodiscard]] std::size_t pending_bytes() const { return buffer_.size() - consumed_; }
    /// The header of the message being received, once its 16 bytes are in (next() parses it).
    [[nodiscard]] std::optional<Header> pending_header() const { return header_; }
    /// The sequence number of the last message returned.
    [[nodiscard]] std::uint32_t last_sequence() const { return last_sequence_; }

private:
    std::vector<std::uint8_t> buffer_;
    std::size_t consumed_ = 0;
    std::optional<Header> header_;
    std::uint32_t last_sequence_ = 0;
};

}  // namespace easyreg::net
