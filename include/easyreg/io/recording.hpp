#pragma once
// .ereg recordings: a header (magic, version, camera model, metadata JSON) followed by one
// self-checking record per frame. Byte layout: docs/recording.md.
//
// Append-only: each record is written and flushed whole, so a crash or a full disk costs at
// most the last, partial record. The reader returns every intact frame and reports damage
// (a truncated tail, records whose CRC fails) instead of giving up.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/core/frame.hpp"

namespace easyreg {

inline constexpr std::uint16_t kRecordingVersion = 1;
/// Largest record payload accepted (a 1024x1024 frame plus poses); guards allocations.
inline constexpr std::uint32_t kMaxRecordPayload = 8u * 1024 * 1024 + 4096;

struct RecordedFrame {
    Frame frame;
    std::optional<Pose> T_camera_model_truth;  ///< ground truth, written by the simulator
    /// `serve --record`: the server received this frame but did not process it (a newer one
    /// won), so `replay` skips it to reproduce the served poses.
    bool server_dropped = false;
};

class RecordingWriter {
public:
    /// Creates (truncates) `path` and writes the header. Throws OutputError on failure.
    RecordingWriter(const std::filesystem::path& path, const CameraModel& camera,
                    const std::string& metadata_json = "{}");
    ~RecordingWriter();
    RecordingWriter(const RecordingWriter&) = delete;
    RecordingWriter& operator=(const RecordingWriter&) = delete;

    /// Appends one record and flushes it to the OS. Throws OutputError (naming the file)
    /// when the write fails; the file then ends in at most one partial record.
    void append(const Frame& frame, const std::optional<Pose>& T_camera_model_truth = std::nullopt,
                bool server_dropped = false);
    void close();
    [[nodiscard]] std::uint64_t frames_written() const { return frames_; }

private:
    std::filesystem::path path_;
    std::FILE* file_ = nullptr;
    std::uint64_t frames_ = 0;
};

/// What the reader found wrong, if anything.
struct RecordingDamage {
    std::size_t corrupt_records = 0;   ///< records skipped because their CRC or framing failed
    std::size_t skipped_bytes = 0;     ///< bytes passed over while resynchronising
    bool truncated_tail = false;       ///< the file ends inside a record
    std::size_t tail_bytes = 0;        ///< size of that partial record
    [[nodiscard]] bool any() const { return corrupt_records > 0 || truncated_tail; }
    [[nodiscard]] std::string describe() const;
};

class RecordingReader {
public:
    /// Opens and checks the header. Throws InputError (naming the file) when the header is
    /// missing, damaged or of an unknown version; frame damage is reported, not thrown.
    explicit RecordingReader(const std::filesystem::path& path);
    ~RecordingReader();
    RecordingReader(const RecordingReader&) = delete;
    RecordingReader& operator=(const RecordingReader&) = delete;

    [[nodiscard]] const CameraModel& camera() const { return *camera_; }
    [[nodiscard]] const std::string& metadata_json() const { return metadata_; }
    [[nodiscard]] std::uint16_t version() const { return version_; }

    /// The next intact frame, or nullopt at the end of the file. Damaged records are skipped
    /// (and counted in damage()).
    std::optional<RecordedFrame> next();
    [[nodiscard]] const RecordingDamage& damage() const { return damage_; }

private:
    bool read_at(std::uint64_t offset, void* out, std::size_t n);
    std::optional<std::uint64_t> find_magic(std::uint64_t from);

    std::filesystem::path path_;
    std::FILE* file_ = nullptr;
    std::uint64_t size_ = 0;
    std::uint64_t offset_ = 0;
    std::uint16_t version_ = 0;
    std::unique_ptr<CameraModel> camera_;
    std::string metadata_;
    RecordingDamage damage_;
};

}  // namespace easyreg
