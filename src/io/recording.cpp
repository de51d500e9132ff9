#include "easyreg/core/errors.hpp"
#include "easyreg/io/recording.hpp"

#include <cstring>
#include <stdexcept>

#include "easyreg/io/byte_io.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/io/mesh_io.hpp"

namespace easyreg {
namespace {

constexpr char kFileMagic[4] = {'E', 'R', 'E', 'G'};
constexpr char kRecordMagic[4] = {'F', 'R', 'A', 'M'};
constexpr std::uint8_t kHasRigPose = 1u << 0;
constexpr std::uint8_t kHasTruth = 1u << 1;
constexpr std::uint8_t kServerDropped = 1u << 2;
constexpr std::uint32_t kMaxHeader = 64u * 1024 * 1024;

void put_pose(detail::ByteWriter& w, const Pose& T) { detail::put_pose_rows(w, T); }
Pose get_pose(detail::ByteReader& r, const char* what) { return detail::get_pose_rows(r, what); }

}  // namespace

std::string RecordingDamage::describe() const {
    if (!any()) return "none";
    std::string s;
    if (corrupt_records > 0)
        s += std::to_string(corrupt_records) + " corrupt record(s) skipped (" +
             std::to_string(skipped_bytes) + " bytes)";
    if (truncated_tail) {
        if (!s.empty()) s += "; ";
        s += "file ends inside a record (" + std::to_string(tail_bytes) +
             " bytes of a partial last frame)";
    }
    return s;
}

RecordingWriter::RecordingWriter(const std::filesystem::path& path, const CameraModel& camera,
                                 const std::string& metadata_json)
    : path_(path) {
    file_ = std::fopen(path.string().c_str(), "wb");
    if (!file_) throw OutputError(path.string() + ": cannot create recording: " + std::strerror(errno));
    const auto cam = serialize_camera(camera);
    detail::ByteWriter w;
    w.put_bytes(kFileMagic, 4);
    w.put(kRecordingVersion);
    w.put(std::uint16_t{0});  // flags, reserved
    w.put(static_cast<std::uint32_t>(cam.size() + 4 + metadata_json.size()));
    w.put_bytes(cam.data(), cam.size());
    w.put(static_cast<std::uint32_t>(metadata_json.size()));
    w.put_bytes(metadata_json.data(), metadata_json.size());
    w.put(detail::crc32(w.bytes().data(), w.bytes().size()));
    if (std::fwrite(w.bytes().data(), 1, w.bytes().size(), file_) != w.bytes().size() ||
        std::fflush(file_) != 0) {
        std::fclose(file_);
        file_ = nullptr;
        throw OutputError(path.string() + ": cannot write recording header");
    }
}

RecordingWriter::~RecordingWriter() {
    if (file_) std::fclose(file_);
}

void RecordingWriter::close() {
    if (file_ && std::fclose(file_) != 0) {
        file_ = nullptr;
        throw OutputError(path_.string() + ": closing the recording failed");
    }
    file_ = nullptr;
}

void RecordingWriter::append(const Frame& frame, const std::optional<Pose>& truth, bool server_dropped) {
    if (!file_) throw OutputError(path_.string() + ": recording is closed");
    if (!frame.consistent()) throw std::invalid_argument("frame arrays do not match its size");
    detail::ByteWriter w;
    w.put_bytes(kRecordMagic, 4);
    w.put(std::uint32_t{0});  // payload length, patched below
    const std::uint8_t flags =
        (frame.T_world_rig ? kHasRigPose : 0) | (truth ? kHasTruth : 0) | (server_dropped ? kServerDropped : 0);
    w.put(frame.sequence);
    w.put(frame.host_ticks);
    w.put(flags);
    w.put_bytes("\0\0\0", 3);
    w.put(static_cast<std::uint16_t>(frame.width));
    w.put(static_cast<std::uint16_t>(frame.height));
    if (frame.T_world_rig) put_pose(w, *frame.T_world_rig);
    if (truth) put_pose(w, *truth);
    w.put_bytes(frame.depth_mm.data(), frame.depth_mm.size() * 2);
    w.put_bytes(frame.active_brightness.data(), frame.active_brightness.size() * 2);
    auto& b = w.bytes();
    const auto payload = static_cast<std::uint32_t>(b.size() - 8);
    if (payload > kMaxRecordPayload) throw std::invalid_argument("frame too large to record");
    std::memcpy(b.data() + 4, &payload, 4);
    const std::uint32_t crc = detail::crc32(b.data() + 4, b.size() - 4);
    w.put(crc);
    if (std::fwrite(b.data(), 1, b.size(), file_) != b.size() || std::fflush(file_) != 0)
        throw OutputError(path_.string() + ": writing frame " + std::to_string(frames_) +
                                 " failed: " + std::strerror(errno) +
                                 " (the recording keeps every earlier frame)");
    ++frames_;
}

RecordingReader::RecordingReader(const std::filesystem::path& path) : path_(path) {
    const std::string name = path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw InputError(name + ": no such recording");
    size_ = std::filesystem::file_size(path, ec);
    file_ = std::fopen(name.c_str(), "rb");
    if (!file_) throw InputError(name + ": cannot open: " + std::strerror(errno));
    std::uint8_t fixed[12];
    if (!read_at(0, fixed, sizeof fixed)) throw InputError(name + ": too short to be a recording");
    if (std::memcmp(fixed, kFileMagic, 4) != 0) throw InputError(name + ": not an .ereg recording (bad magic)");
    std::memcpy(&version_, fixed + 4, 2);
    if (version_ != kRecordingVersion)
        throw InputError(name + ": recording version " + std::to_string(version_) +
                         " is not supported (this build reads version " +
                         std::to_string(kRecordingVersion) + ")");
    std::uint32_t header_len;
    std::memcpy(&header_len, fixed + 8, 4);
    if (header_len > kMaxHeader || 12ull + header_len + 4 > size_)
        throw InputError(name + ": header is truncated or damaged (declares " +
                         std::to_string(header_len) + " bytes)");
    std::vector<std::uint8_t> header(12 + header_len + 4);
    if (!read_at(0, header.data(), header.size())) throw InputError(name + ": cannot read header");
    std::uint32_t crc;
    std::memcpy(&crc, header.data() + 12 + header_len, 4);
    if (crc != detail::crc32(header.data(), 12 + header_len))
        throw InputError(name + ": header CRC mismatch: the header (camera model) is damaged");
    std::size_t cam_len = 0;
    camera_ = deserialize_camera(header.data() + 12, header_len, name + " (camera block)", &cam_len);
    detail::ByteReader meta(header.data() + 12 + cam_len, header_len - cam_len, name + " (metadata)");
    const auto meta_len = meta.get<std::uint32_t>("metadata length");
    if (meta_len > meta.remaining())  // before sizing anything from it
        throw InputError(name + ": the metadata claims " + std::to_string(meta_len) + " bytes but the header holds " +
                         std::to_string(meta.remaining()));
    metadata_.resize(meta_len);
    meta.get_bytes(metadata_.data(), meta_len, "metadata");
    // Every reader (inspect, replay, a served replay) copies or prints the metadata as JSON.
    check_json_depth(metadata_, name + " (metadata)");
    offset_ = header.size();
}

RecordingReader::~RecordingReader() {
    if (file_) std::fclose(file_);
}

bool RecordingReader::read_at(std::uint64_t offset, void* out, std::size_t n) {
    if (offset + n > size_) return false;
    if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) return false;
    return std::fread(out, 1, n, file_) == n;
}

std::optional<std::uint64_t> RecordingReader::find_magic(std::uint64_t from) {
    std::vector<char> buf(1 << 20);
    while (from + 4 <= size_) {
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(buf.size(), size_ - from));
        if (!read_at(from, buf.data(), n)) return std::nullopt;
        for (std::size_t i = 0; i + 4 <= n; ++i)
            if (std::memcmp(buf.data() + i, kRecordMagic, 4) == 0) return from + i;
        if (n < 4) break;
        from += n - 3;  // overlap so a magic split across chunks is found
    }
    return std::nullopt;
}

std::optional<RecordedFrame> RecordingReader::next() {
    while (offset_ < size_) {
        const std::uint64_t left = size_ - offset_;
        std::uint8_t head[8];
        if (left < 8 || !read_at(offset_, head, 8)) {
            damage_.truncated_tail = true;
            damage_.tail_bytes = left;
            offset_ = size_;
            return std::nullopt;
        }
        std::uint32_t payload;
        std::memcpy(&payload, head + 4, 4);
        const bool magic_ok = std::memcmp(head, kRecordMagic, 4) == 0;
        if (magic_ok && payload <= kMaxRecordPayload && 8ull + payload + 4 > left) {
            // A plausible record that the file ends inside: the partial last frame.
            auto later = find_magic(offset_ + 4);
            if (!later) {
                damage_.truncated_tail = true;
                damage_.tail_bytes = left;
                offset_ = size_;
                return std::nullopt;
            }
        }
        if (magic_ok && payload <= kMaxRecordPayload && 8ull + payload + 4 <= left) {
            std::vector<std::uint8_t> rec(8 + payload + 4);
            if (read_at(offset_, rec.data(), rec.size())) {
                std::uint32_t crc;
                std::memcpy(&crc, rec.data() + 8 + payload, 4);
                if (crc == detail::crc32(rec.data() + 4, 4 + payload)) try {
                    detail::ByteReader r(rec.data() + 8, payload, path_.string() + " (frame record)");
                    RecordedFrame out;
                    Frame& f = out.frame;
                    f.sequence = r.get<std::uint64_t>("sequence");
                    f.host_ticks = r.get<std::int64_t>("host ticks");
                    const auto flags = r.get<std::uint8_t>("flags");
                    std::uint8_t reserved[3];
                    r.get_bytes(reserved, 3, "reserved");
                    f.width = r.get<std::uint16_t>("width");
                    f.height = r.get<std::uint16_t>("height");
                    if (flags & kHasRigPose) f.T_world_rig = get_pose(r, "T_world_rig");
                    if (flags & kHasTruth) out.T_camera_model_truth = get_pose(r, "T_camera_model");
                    out.server_dropped = (flags & kServerDropped) != 0;
                    // The claimed size must fit the record before the images are sized from it.
                    if (f.pixel_count() * 4 != r.remaining())
                        throw InputError("record claims " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                                         " pixels for " + std::to_string(r.remaining()) + " image bytes");
                    f.depth_mm.resize(f.pixel_count());
                    f.active_brightness.resize(f.pixel_count());
                    r.get_bytes(f.depth_mm.data(), f.pixel_count() * 2, "depth image");
                    r.get_bytes(f.active_brightness.data(), f.pixel_count() * 2, "brightness image");
                    if (r.remaining() != 0) throw InputError("record has trailing bytes");
                    offset_ += rec.size();
                    return out;
                } catch (const InputError&) {
                    // CRC-valid but inconsistent fields: treated like any other damage below.
                }
            }
        }
        // Damaged framing or CRC: skip to the next record magic and count what was lost.
        ++damage_.corrupt_records;
        auto later = find_magic(offset_ + 1);
        const std::uint64_t resume = later ? *later : size_;
        damage_.skipped_bytes += resume - offset_;
        offset_ = resume;
    }
    return std::nullopt;
}

}  // namespace easyreg
