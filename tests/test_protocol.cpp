// Protocol v1 on bytes alone: every message round-trips, the header is refused before any
// payload is read, and malformed payloads are named.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "easyreg/net/protocol.hpp"
#include "easyreg/core/camera_check.hpp"
#include "easyreg/io/camera_io.hpp"
#include "test_support.hpp"

namespace easyreg::net {
namespace {

Message round_trip(const Message& m) {
    const auto bytes = encode(m, 7);
    StreamDecoder d;
    // One byte at a time: reassembly across arbitrary reads.
    std::optional<Message> out;
    for (std::size_t i = 0; i < bytes.size(); ++i) {
        EXPECT_FALSE(out.has_value()) << "message complete before its last byte";
        d.feed(&bytes[i], 1);
        out = d.next();
    }
    EXPECT_TRUE(out.has_value());
    EXPECT_EQ(d.last_sequence(), 7u);
    EXPECT_EQ(d.pending_bytes(), 0u);
    return *out;
}

Pose some_pose() {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Vec3(12.5, -40.25, 512.0);
    return T;
}

Frame small_frame() {
    Frame f = Frame::blank(8, 4, 700);
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
        f.depth_mm[i] = static_cast<std::uint16_t>(300 + i);
        f.active_brightness[i] = static_cast<std::uint16_t>(1000 - i);
    }
    f.sequence = 123456789012ull;
    f.host_ticks = -42;
    f.T_world_rig = some_pose();
    return f;
}

std::vector<std::uint8_t> header(const char magic[4], std::uint16_t version, std::uint16_t type, std::uint32_t length) {
    std::vector<std::uint8_t> h(kHeaderBytes, 0);
    std::memcpy(h.data(), magic, 4);
    std::memcpy(h.data() + 4, &version, 2);
    std::memcpy(h.data() + 6, &type, 2);
    std::memcpy(h.data() + 8, &length, 4);
    return h;
}

ErrorCode decode_error(const std::vector<std::uint8_t>& bytes) {
    StreamDecoder d;
    d.feed(bytes.data(), bytes.size());
    try {
        while (d.next()) {
        }
    } catch (const ProtocolError& e) {
        return e.code();
    }
    ADD_FAILURE() << "no ProtocolError";
    return ErrorCode::internal;
}

TEST(Protocol, HeaderLayoutIsSixteenLittleEndianBytes) {
    const auto bytes = encode(Ping{0x0102030405060708}, 0x0A0B0C0D);
    ASSERT_EQ(bytes.size(), 16u + 8u);
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "EZRG");
    EXPECT_EQ(bytes[4], 1);  // version 1, little-endian
    EXPECT_EQ(bytes[5], 0);
    EXPECT_EQ(bytes[6], 0x06);  // PING
    EXPECT_EQ(bytes[8], 8);     // payload length
    EXPECT_EQ(bytes[12], 0x0D);  // sequence, little-endian
    EXPECT_EQ(bytes[16], 0x08);  // payload, little-endian i64
}

TEST(Protocol, FrameRoundTripsByteForByte) {
    const Frame f = small_frame();
    const auto m = std::get<FrameMessage>(round_trip(FrameMessage{f})).frame;
    EXPECT_EQ(m.width, 8);
    EXPECT_EQ(m.height, 4);
    EXPECT_EQ(m.sequence, f.sequence);
    EXPECT_EQ(m.host_ticks, f.host_ticks);
    EXPECT_EQ(m.depth_mm, f.depth_mm);
    EXPECT_EQ(m.active_brightness, f.active_brightness);
    ASSERT_TRUE(m.T_world_rig.has_value());
    EXPECT_TRUE(m.T_world_rig->isApprox(*f.T_world_rig, 1e-15));
    // A 512x512 AHAT frame is 120 + 4*512*512 payload bytes.
    EXPECT_EQ(encode(FrameMessage{Frame::blank()}, 0).size(), 16u + 120u + 4u * 512 * 512);
    Frame no_rig = f;
    no_rig.T_world_rig.reset();
    EXPECT_FALSE(std::get<FrameMessage>(round_trip(FrameMessage{no_rig})).frame.T_world_rig.has_value());
}

TEST(Protocol, HelloCarriesTheRealUnitRayTable) {
    Hello h;
    h.token = "s3cret";
    h.device = "HoloLens 2";
    h.app = "test";
    h.camera = load_camera(test::shared_data("ahat/ahat_lut_sttar.npy"));
    h.T_rig_camera = some_pose();
    const auto bytes = encode(h, 0);
    EXPECT_LE(bytes.size() - kHeaderBytes, max_payload_bytes(MessageType::hello));
    const Hello out = std::get<Hello>(round_trip(h));
    EXPECT_EQ(out.token, "s3cret");
    EXPECT_EQ(out.device, "HoloLens 2");
    EXPECT_FALSE(out.camera);  // built only when asked: after the server checked the token
    const auto camera = build_hello_camera(out.camera_block);
    EXPECT_EQ(camera->width(), 512);
    for (const auto& [u, v] : {std::pair{256.0, 256.0}, {100.0, 300.0}, {400.0, 60.0}}) {
        const auto a = h.camera->ray(u, v), b = camera->ray(u, v);
        ASSERT_EQ(a.has_value(), b.has_value());
        if (a) EXPECT_LT((*a - *b).norm(), 1e-7);
    }
    ASSERT_TRUE(out.T_rig_camera);
    EXPECT_TRUE(out.T_rig_camera->isApprox(*h.T_rig_camera, 1e-15));
}

TEST(Protocol, EveryOtherMessageRoundTrips) {
    const auto roi = std::get<RoiMessage>(round_trip(RoiMessage{SphereRegion{Vec3(1, 2, 3), 45.0}, RegionFrame::world}));
    EXPECT_EQ(roi.frame, RegionFrame::world);
    EXPECT_DOUBLE_EQ(std::get<SphereRegion>(roi.region).radius_mm, 45.0);
    const auto box = std::get<RoiMessage>(round_trip(RoiMessage{BoxRegion{some_pose(), Vec3(10, 20, 30)}, RegionFrame::camera}));
    EXPECT_TRUE(std::get<BoxRegion>(box.region).T_frame_box.isApprox(some_pose()));
    EXPECT_TRUE(std::holds_alternative<std::monostate>(std::get<RoiMessage>(round_trip(RoiMessage{})).region));

    ToolPointsMessage tp{{Vec3(1, 2, 3), Vec3(4, 5, 6), Vec3(-7, 8, 9.5)}, RegionFrame::world};
    EXPECT_EQ(std::get<ToolPointsMessage>(round_trip(tp)).points_mm, tp.points_mm);
    EXPECT_EQ(std::get<CommandMessage>(round_trip(CommandMessage{Command::pause})).command, Command::pause);

    PoseMessage p;
    p.frame_sequence = 99;
    p.host_ticks = 1234567;
    p.state = TrackingState::lost;
    p.reason = PoseReason::low_support;
    p.flags = pose_flags::kWorldPose | pose_flags::kVelocityValid;
    p.T_camera_model = some_pose();
    p.T_world_model = some_pose().inverse();
    p.rmse_mm = 0.75f;
    p.latency_ms = 3.5f;
    p.linear_velocity_mm_s = Eigen::Vector3f(1, -2, 3);
    const auto bytes = encode(p, 0);
    EXPECT_EQ(bytes.size() - kHeaderBytes, 256u);  // docs/protocol.md: POSE is 256 bytes
    const auto q = std::get<PoseMessage>(round_trip(p));
    EXPECT_EQ(q.state, TrackingState::lost);
    EXPECT_EQ(q.reason, PoseReason::low_support);
    EXPECT_EQ(q.flags, p.flags);
    EXPECT_TRUE(q.T_camera_model.isApprox(p.T_camera_model, 1e-15));
    EXPECT_TRUE(q.T_world_model.isApprox(p.T_world_model, 1e-15));
    EXPECT_FLOAT_EQ(q.rmse_mm, 0.75f);
    EXPECT_EQ(q.linear_velocity_mm_s, p.linear_velocity_mm_s);

    EXPECT_EQ(std::get<ErrorMessage>(round_trip(ErrorMessage{ErrorCode::busy, "busy"})).code, ErrorCode::busy);
    EXPECT_EQ(std::get<StatusMessage>(round_trip(StatusMessage{"{\"state\":\"TRACKING\"}"})).json, "{\"state\":\"TRACKING\"}");
    EXPECT_EQ(std::get<Pong>(round_trip(Pong{5, 6})).server_ticks, 6);
    EXPECT_EQ(std::get<Welcome>(round_trip(Welcome{"easyreg", "spine.ply", 5000})).model_points, 5000u);
}

TEST(Protocol, ViewerRoleIsBitTwoOfHelloAndBitZeroOfWelcome) {
    Hello h;
    h.device = "display";
    h.viewer = true;
    const auto bytes = encode(h, 7);
    ASSERT_EQ(bytes.size(), kHeaderBytes + 7 + 7);  // three strings, then the flags byte
    EXPECT_EQ(bytes.back(), 0x04);
    EXPECT_TRUE(std::get<Hello>(round_trip(h)).viewer);
    EXPECT_FALSE(std::get<Hello>(round_trip(Hello{})).viewer);
    // A viewer streams no frames: a camera or T_rig_camera with the viewer bit is a client bug.
    Hello bad = h;
    bad.T_rig_camera = some_pose();
    auto wire = encode(bad, 7);
    EXPECT_EQ(decode_error(wire), ErrorCode::malformed);

    Welcome w{"easyreg", "spine.ply", 5000, true};
    const auto wb = encode(w, 7);
    EXPECT_EQ(wb[kHeaderBytes + 2], 0x01);  // the u16 after the version, formerly reserved
    EXPECT_TRUE(std::get<Welcome>(round_trip(w)).viewer);
    EXPECT_FALSE(std::get<Welcome>(round_trip(Welcome{"easyreg", "spine.ply", 5000, false})).viewer);
}

TEST(Protocol, HeaderIsRefusedBeforeThePayloadArrives) {
    EXPECT_EQ(decode_error(header("EZRX", 1, 2, 10)), ErrorCode::bad_magic);
    EXPECT_EQ(decode_error(header("EZRG", 2, 2, 10)), ErrorCode::unsupported_version);
    EXPECT_EQ(decode_error(header("EZRG", 1, 0x99, 10)), ErrorCode::unknown_type);
    // A FRAME promising 4 GB: refused from the 16 header bytes alone, nothing allocated for it.
    EXPECT_EQ(decode_error(header("EZRG", 1, 2, 0xFFFFFFF0u)), ErrorCode::too_large);
    EXPECT_EQ(decode_error(header("EZRG", 1, 6, 9)), ErrorCode::too_large);  // PING is 8 bytes
    std::vector<std::uint8_t> garbage(64);
    for (std::size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<std::uint8_t>(i * 37 + 11);
    EXPECT_EQ(decode_error(garbage), ErrorCode::bad_magic);
}

TEST(Protocol, MalformedPayloadsAreNamed) {
    auto with_payload = [](std::uint16_t type, const std::vector<std::uint8_t>& payload) {
        auto h = header("EZRG", 1, type, static_cast<std::uint32_t>(payload.size()));
        for (const std::uint8_t b : payload) h.push_back(b);
        return h;
    };
    // A FRAME whose images are one pixel short of width x height.
    auto frame = encode(FrameMessage{small_frame()}, 0);
    frame.resize(frame.size() - 2);
    const std::uint32_t shorter = static_cast<std::uint32_t>(frame.size() - kHeaderBytes);
    std::memcpy(frame.data() + 8, &shorter, 4);
    EXPECT_EQ(decode_error(frame), ErrorCode::malformed);
    // A FRAME of width 0.
    auto zero = encode(FrameMessage{small_frame()}, 0);
    zero[kHeaderBytes + 20] = 0;
    zero[kHeaderBytes + 21] = 0;
    EXPECT_EQ(decode_error(zero), ErrorCode::malformed);
    // A FRAME whose rig pose is not a rotation.
    auto skew = encode(FrameMessage{small_frame()}, 0);
    const double two = 2.0;
    std::memcpy(skew.data() + kHeaderBytes + 24, &two, 8);
    EXPECT_EQ(decode_error(skew), ErrorCode::malformed);
    EXPECT_EQ(decode_error(with_payload(0x05, {9, 0, 0, 0})), ErrorCode::malformed);  // COMMAND 9
    EXPECT_EQ(decode_error(with_payload(0x03, {7, 0, 0, 0})), ErrorCode::malformed);  // ROI shape 7
    EXPECT_EQ(decode_error(with_payload(0x04, {0, 0, 0, 0, 5, 0, 0, 0})), ErrorCode::malformed);  // 5 points, none sent
    auto ping = encode(Ping{1}, 0);
    ping.push_back(0);
    const std::uint32_t nine = 9;
    std::memcpy(ping.data() + 8, &nine, 4);
    try {
        StreamDecoder d;
        d.feed(ping.data(), ping.size());
        (void)d.next();
        ADD_FAILURE() << "trailing byte accepted";
    } catch (const ProtocolError& e) {
        EXPECT_EQ(e.code(), ErrorCode::too_large);
    }
    // HELLO with a pinhole camera block of 65535 x 65535 pixels: refused before any model is
    // built for it (it would allocate per pixel).
    std::vector<std::uint8_t> hello = {0, 0, 0, 0, 0, 0, 1, 77, 0, 0, 0, 2, 0xFF, 0xFF, 0xFF, 0xFF};
    hello.resize(7 + 4 + 77, 0);
    EXPECT_EQ(decode_error(with_payload(0x01, hello)), ErrorCode::malformed);
    // HELLO whose token length runs past the message.
    EXPECT_EQ(decode_error(with_payload(0x01, {0xFF, 0x03, 'a'})), ErrorCode::malformed);
}

/// A pinhole camera block: kind 2, size, fx fy cx cy, five distortion coefficients.
std::vector<std::uint8_t> pinhole_block(int w, int h, double fx, double fy, double cx, double cy, double k1 = 0) {
    std::vector<std::uint8_t> b = {2, static_cast<std::uint8_t>(w & 0xFF), static_cast<std::uint8_t>(w >> 8),
                                   static_cast<std::uint8_t>(h & 0xFF), static_cast<std::uint8_t>(h >> 8)};
    for (double v : {fx, fy, cx, cy, k1, 0.0, 0.0, 0.0, 0.0}) {
        std::uint8_t bytes[8];
        std::memcpy(bytes, &v, 8);
        b.insert(b.end(), bytes, bytes + 8);
    }
    return b;
}

ErrorCode camera_error(const std::vector<std::uint8_t>& block) {
    try {
        (void)build_hello_camera(block);
    } catch (const ProtocolError& e) {
        return e.code();
    }
    return ErrorCode::internal;  // not refused
}

TEST(Protocol, HelloCamerasThatMapNoUsableRayAreRefusedAsBadCamera) {
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    EXPECT_NO_THROW((void)build_hello_camera(pinhole_block(512, 512, 250, 250, 256, 256)));
    EXPECT_EQ(camera_error(pinhole_block(512, 512, nan, 250, 256, 256)), ErrorCode::bad_camera);
    EXPECT_EQ(camera_error(pinhole_block(512, 512, 250, 250, nan, 256)), ErrorCode::bad_camera);
    EXPECT_EQ(camera_error(pinhole_block(512, 512, inf, inf, 256, 256)), ErrorCode::bad_camera);
    EXPECT_EQ(camera_error(pinhole_block(512, 512, 1e-300, 1e-300, 256, 256)), ErrorCode::bad_camera);
    EXPECT_EQ(camera_error(pinhole_block(512, 512, 250, 250, 256, 256, nan)), ErrorCode::bad_camera);
    // A unit-ray table that is almost all NaN: one row of real rays, the rest holes.
    const auto real = load_camera(test::shared_data("ahat/ahat_lut_sttar.npy"));
    EXPECT_FALSE(camera_usability_problem(*real).has_value()) << *camera_usability_problem(*real);
    std::vector<std::uint8_t> table = serialize_camera(*real);
    const float fnan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t i = 5 + 12 * 512; i + 4 <= table.size(); i += 4) std::memcpy(&table[i], &fnan, 4);
    try {
        (void)build_hello_camera(table);
        ADD_FAILURE() << "an almost all-NaN table was accepted";
    } catch (const ProtocolError& e) {
        EXPECT_EQ(e.code(), ErrorCode::bad_camera);
        EXPECT_NE(std::string(e.what()).find("usable ray"), std::string::npos) << e.what();
    }
}

TEST(Protocol, DecodingAHelloBuildsNoCamera) {
    // A 77-byte HELLO naming a 1024 x 1024 pinhole: decoding it must cost no per-pixel work
    // (the server checks the token first and builds the camera off its network thread).
    Hello h;
    h.camera_block = pinhole_block(1024, 1024, 500, 500, 512, 512, 0.1);
    const auto bytes = encode(h, 0);
    StreamDecoder d;
    d.feed(bytes.data(), bytes.size());
    const Hello out = std::get<Hello>(*d.next());
    EXPECT_FALSE(out.camera);
    EXPECT_EQ(out.camera_block, h.camera_block);
    EXPECT_EQ(build_hello_camera(out.camera_block)->width(), 1024);
}

TEST(Protocol, TwoMessagesInOneReadAndOneSplitAcrossReads) {
    auto a = encode(Ping{1}, 1), b = encode(CommandMessage{Command::reset}, 2);
    std::vector<std::uint8_t> both = a;
    both.insert(both.end(), b.begin(), b.begin() + 5);
    StreamDecoder d;
    d.feed(both.data(), both.size());
    EXPECT_TRUE(std::holds_alternative<Ping>(*d.next()));
    EXPECT_FALSE(d.next().has_value());
    EXPECT_EQ(d.pending_bytes(), 5u);
    d.feed(b.data() + 5, b.size() - 5);
    EXPECT_EQ(std::get<CommandMessage>(*d.next()).command, Command::reset);
}

}  // namespace
}  // namespace easyreg::net
