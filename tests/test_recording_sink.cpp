// `serve --record`'s sink: it never overwrites a recording unless asked, an unwritable path
// fails at start, and a failure mid-session is told (status error, failure()) — no frame goes
// unrecorded silently.
#include <gtest/gtest.h>

#include <fstream>

#include "easyreg/core/errors.hpp"
#include "easyreg/session/events_file.hpp"
#include "easyreg/session/recording_sink.hpp"
#include "server_harness.hpp"
#include "test_support.hpp"

namespace easyreg::session {
namespace {

std::string read_all(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

SessionFrame frame_to_record(std::uint64_t sequence) {
    static const auto frame = std::make_shared<const Frame>(net::shared().frames[0]);
    SessionFrame f;
    f.frame = frame;
    f.camera = net::shared().camera;
    (void)sequence;
    return f;
}

TEST(RecordingSink, AnExistingRecordingIsNeverOverwrittenUnlessAsked) {
    const test::TempDir dir;
    const auto rec = dir / "session.ereg";
    std::ofstream(rec) << "419 frames of a real session";
    try {
        RecordingSink sink(rec);
        ADD_FAILURE() << "an existing recording was opened for writing";
    } catch (const OutputError& e) {
        EXPECT_NE(std::string(e.what()).find("--overwrite"), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_all(rec), "419 frames of a real session");
    // Its events file alone is protected too.
    const auto rec2 = dir / "other.ereg";
    std::ofstream(events_path(rec2)) << "{}\n";
    EXPECT_THROW(RecordingSink{rec2}, OutputError);
    EXPECT_FALSE(std::filesystem::exists(rec2));
    // Asked: replaced.
    {
        RecordingSink sink(rec, "{}", {}, true);
        sink.on_frame(frame_to_record(1));
        sink.on_close();
        EXPECT_EQ(sink.frames_recorded(), 1u);
    }
    EXPECT_NE(read_all(rec), "419 frames of a real session");
}

TEST(RecordingSink, AnUnwritablePathFailsAtStartAndNothingRecordedLeavesNoFile) {
    const test::TempDir dir;
    EXPECT_THROW(RecordingSink(dir / "no such dir" / "x.ereg"), OutputError);
    const auto rec = dir / "empty.ereg";
    {
        RecordingSink sink(rec);
        EXPECT_TRUE(std::filesystem::exists(rec));  // reserved at once
        sink.on_close();
    }
    EXPECT_FALSE(std::filesystem::exists(rec));
    EXPECT_FALSE(std::filesystem::exists(events_path(rec)));
}

TEST(RecordingSink, AFailureMidSessionIsToldAndKept) {
    const test::TempDir dir;
    const auto rec = dir / "fails.ereg";
    std::vector<StatusEvent> told;
    RecordingSink sink(rec, "{}", [&](StatusEvent e) { told.push_back(std::move(e)); });
    // The disk goes away under it: its path becomes a directory it cannot open as a file.
    std::filesystem::remove(rec);
    std::filesystem::create_directory(rec);
    sink.on_frame(frame_to_record(1));
    EXPECT_EQ(sink.frames_recorded(), 0u);
    ASSERT_EQ(told.size(), 1u);
    ASSERT_TRUE(std::holds_alternative<SessionError>(told[0]));
    EXPECT_NE(std::get<SessionError>(told[0]).message.find("NOT recorded"), std::string::npos);
    EXPECT_NE(sink.failure().find("after 0 frames"), std::string::npos) << sink.failure();
    sink.on_close();
}

TEST(RecordingSink, EventsBeforeTheFirstFrameAreBounded) {
    const test::TempDir dir;
    const auto rec = dir / "flood.ereg";
    std::vector<StatusEvent> told;
    RecordingSink sink(rec, "{}", [&](StatusEvent e) { told.push_back(std::move(e)); });
    ToolPointsMessage big;
    big.points_mm.assign(2000, Vec3(1.5, 2.5, 400.25));
    for (int i = 0; i < 800; ++i) sink.on_event(big, 1);  // ~29 MB of JSON before any frame
    sink.on_frame(frame_to_record(1));
    sink.on_close();
    const auto bytes = std::filesystem::file_size(events_path(rec));
    EXPECT_LE(bytes, RecordingSink::kMaxPendingEventBytes + 200000);
    EXPECT_GT(bytes, RecordingSink::kMaxPendingEventBytes / 2);
    EXPECT_NE(read_all(events_path(rec)).find("events_not_recorded"), std::string::npos);
    ASSERT_FALSE(told.empty());
    EXPECT_TRUE(std::holds_alternative<SessionError>(told[0]));
}

}  // namespace
}  // namespace easyreg::session
