// .ereg recordings: exact round trip, and what survives truncation and corruption.
#include <gtest/gtest.h>

#include <fstream>

#include "easyreg/io/recording.hpp"
#include "easyreg/io/recording_summary.hpp"
#include "easyreg/session/recording_source.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

Frame numbered_frame(int k) {
    Frame f = Frame::blank();
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
        f.depth_mm[i] = static_cast<std::uint16_t>((i * 7 + k * 13) % 4096);
        f.active_brightness[i] = static_cast<std::uint16_t>((i * 3 + k) % 65536);
    }
    f.sequence = 100 + k;
    f.host_ticks = 1'000'000 + k * 222'222;  // 45 Hz in 100 ns ticks
    if (k % 2 == 0) {
        Pose T = Pose::Identity();
        T.translation() = Vec3(k, -k, 2.5 * k);
        T.linear() = Eigen::AngleAxisd(0.1 * k, Vec3(1, 2, 3).normalized()).toRotationMatrix();
        f.T_world_rig = T;
    }
    return f;
}

Pose truth_of(int k) {
    Pose T = Pose::Identity();
    T.translation() = Vec3(10.0 * k, 0.5, 480.0);
    return T;
}

std::filesystem::path write_recording(const test::TempDir& dir, int frames) {
    const auto path = dir / "rec.ereg";
    RecordingWriter w(path, test::ahat_camera(), R"({"test": true})");
    for (int k = 0; k < frames; ++k)
        w.append(numbered_frame(k), k == 3 ? std::nullopt : std::optional<Pose>(truth_of(k)));
    w.close();
    return path;
}

std::vector<RecordedFrame> read_all(const std::filesystem::path& path, RecordingDamage* damage = nullptr) {
    RecordingReader r(path);
    std::vector<RecordedFrame> out;
    while (auto f = r.next()) out.push_back(std::move(*f));
    if (damage) *damage = r.damage();
    return out;
}

TEST(Recording, RoundTripIsExact) {
    test::TempDir dir;
    const auto path = write_recording(dir, 6);
    RecordingReader r(path);
    EXPECT_EQ(r.metadata_json(), R"({"test": true})");
    EXPECT_EQ(r.camera().pixel_rays(), test::ahat_camera().pixel_rays());
    int k = 0;
    while (auto rec = r.next()) {
        const Frame expect = numbered_frame(k);
        EXPECT_EQ(rec->frame.depth_mm, expect.depth_mm);
        EXPECT_EQ(rec->frame.active_brightness, expect.active_brightness);
        EXPECT_EQ(rec->frame.sequence, expect.sequence);
        EXPECT_EQ(rec->frame.host_ticks, expect.host_ticks);
        ASSERT_EQ(rec->frame.T_world_rig.has_value(), expect.T_world_rig.has_value());
        if (expect.T_world_rig) EXPECT_TRUE(rec->frame.T_world_rig->isApprox(*expect.T_world_rig, 0));
        ASSERT_EQ(rec->T_camera_model_truth.has_value(), k != 3);
        if (k != 3) EXPECT_TRUE(rec->T_camera_model_truth->isApprox(truth_of(k), 0));
        ++k;
    }
    EXPECT_EQ(k, 6);
    EXPECT_FALSE(r.damage().any());
}

TEST(Recording, TruncatedTailLosesOnlyThePartialFrame) {
    test::TempDir dir;
    const auto path = write_recording(dir, 5);
    const auto full = std::filesystem::file_size(path);
    // Cut at several places inside the last record, including inside its 8-byte head.
    // magic + length, fixed fields, two poses (frame 4 has a rig pose and truth), images, CRC
    const std::uint64_t record_size = 8 + 24 + 2 * 96 + 512 * 512 * 4 + 4;
    for (std::uint64_t cut : {full - 1, full - 1000, full - record_size + 100, full - record_size + 3}) {
        std::filesystem::copy_file(path, dir / "cut.ereg", std::filesystem::copy_options::overwrite_existing);
        std::filesystem::resize_file(dir / "cut.ereg", cut);
        RecordingDamage dmg;
        const auto frames = read_all(dir / "cut.ereg", &dmg);
        ASSERT_EQ(frames.size(), 4u) << "cut at " << cut;
        EXPECT_TRUE(dmg.truncated_tail);
        EXPECT_EQ(dmg.corrupt_records, 0u);
        EXPECT_EQ(frames.back().frame.sequence, 103u);
        const auto s = summarize_recording(dir / "cut.ereg");
        EXPECT_EQ(s.frames, 4u);
        EXPECT_TRUE(s.damage.truncated_tail);
    }
}

TEST(Recording, CorruptRecordIsSkippedAndTheRestRecovered) {
    test::TempDir dir;
    const auto path = write_recording(dir, 5);
    // Locate frame 2's record by reading the layout: header, then records back to back.
    std::vector<std::uint64_t> starts;
    {
        std::ifstream in(path, std::ios::binary);
        std::vector<char> all((std::istreambuf_iterator<char>(in)), {});
        for (std::size_t i = 0; i + 4 <= all.size(); ++i)
            if (std::memcmp(all.data() + i, "FRAM", 4) == 0) starts.push_back(i);
    }
    ASSERT_GE(starts.size(), 5u);
    for (std::uint64_t where : {starts[2] + 200000, starts[2] + 5}) {  // inside the depth image; in the length field
        std::filesystem::copy_file(path, dir / "bad.ereg", std::filesystem::copy_options::overwrite_existing);
        {
            std::fstream f(dir / "bad.ereg", std::ios::in | std::ios::out | std::ios::binary);
            f.seekg(static_cast<std::streamoff>(where));
            const char c = static_cast<char>(f.get());
            f.seekp(static_cast<std::streamoff>(where));
            f.put(static_cast<char>(c ^ 0x5a));
        }
        RecordingDamage dmg;
        const auto frames = read_all(dir / "bad.ereg", &dmg);
        ASSERT_EQ(frames.size(), 4u) << "damage at byte " << where;
        EXPECT_EQ(dmg.corrupt_records, 1u);
        EXPECT_FALSE(dmg.truncated_tail);
        std::vector<std::uint64_t> seqs;
        for (const auto& f : frames) seqs.push_back(f.frame.sequence);
        EXPECT_EQ(seqs, (std::vector<std::uint64_t>{100, 101, 103, 104}));
        EXPECT_EQ(summarize_recording(dir / "bad.ereg").sequence_gaps, 1u);
    }
}

TEST(Recording, DamagedHeaderOrWrongFileIsRefused) {
    test::TempDir dir;
    const auto path = write_recording(dir, 2);
    {
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(5000);  // inside the camera table
        f.put('\x01');
    }
    EXPECT_THROW(RecordingReader{path}, InputError);
    std::ofstream(dir / "text.ereg") << "hello, not a recording";
    EXPECT_THROW(RecordingReader{dir / "text.ereg"}, InputError);
    std::ofstream(dir / "empty.ereg");
    EXPECT_THROW(RecordingReader{dir / "empty.ereg"}, InputError);
    EXPECT_THROW(RecordingReader{dir / "nope.ereg"}, InputError);
}

TEST(Recording, SummaryReportsRateAndPixels) {
    test::TempDir dir;
    const auto path = write_recording(dir, 10);
    const auto s = summarize_recording(path);
    EXPECT_EQ(s.frames, 10u);
    EXPECT_NEAR(s.duration_s, 9 * 0.0222222, 1e-6);
    EXPECT_NEAR(s.fps, 45.0, 0.01);
    EXPECT_EQ(s.frames_with_ground_truth, 9u);
    EXPECT_EQ(s.frames_with_rig_pose, 5u);
    EXPECT_EQ(s.sequence_gaps, 0u);
    // numbered_frame's depths cycle through 0..4095: 4089 of 4096 values are valid.
    EXPECT_NEAR(s.valid_pixel_fraction, 4089.0 / 4096.0, 1e-3);
}

}  // namespace
}  // namespace easyreg

namespace easyreg {
namespace {

/// The web view's play / pause / step on a replay: paused, the source hands over nothing;
/// a step hands over exactly one frame; play resumes in order.
TEST(RecordingSource, PlaybackPausesStepsAndPlays) {
    test::TempDir dir;
    const auto path = write_recording(dir, 6);
    auto playback = std::make_shared<session::PlaybackControl>();
    session::RecordingSource source(path, {false, false, playback});
    auto frames_in = [](const session::SourceBatch& b) {
        std::vector<std::uint64_t> seq;
        for (const auto& item : b.items)
            if (const auto* f = std::get_if<session::SourceFrame>(&item)) seq.push_back(f->frame.sequence);
        return seq;
    };
    EXPECT_EQ(frames_in(source.take(std::chrono::milliseconds(50))), std::vector<std::uint64_t>{100});
    playback->pause();
    EXPECT_FALSE(playback->playing());
    EXPECT_TRUE(frames_in(source.take(std::chrono::milliseconds(50))).empty());
    EXPECT_TRUE(frames_in(source.take(std::chrono::milliseconds(50))).empty());
    playback->step();
    EXPECT_EQ(frames_in(source.take(std::chrono::milliseconds(50))), std::vector<std::uint64_t>{101});
    EXPECT_TRUE(frames_in(source.take(std::chrono::milliseconds(50))).empty()) << "a step is one frame";
    playback->play();
    std::vector<std::uint64_t> rest;
    for (int i = 0; i < 6; ++i)
        for (auto s : frames_in(source.take(std::chrono::milliseconds(50)))) rest.push_back(s);
    EXPECT_EQ(rest, (std::vector<std::uint64_t>{102, 103, 104, 105}));
}

}  // namespace
}  // namespace easyreg
