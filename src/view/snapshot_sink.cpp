#include "easyreg/view/snapshot_sink.hpp"

#include <cstdio>
#include <fstream>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/view/frame_pictures.hpp"

namespace easyreg::view {

SnapshotSink::SnapshotSink(std::filesystem::path dir, const PointCloud& model, std::function<void(session::StatusEvent)> report)
    : dir_(std::move(dir)), model_(model), report_(std::move(report)) {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    // Found out at start, not at the first registration: a surgeon relying on the pictures
    // must not learn at the end of a case that none were written.
    const auto probe = dir_ / ".easyreg-write-test";
    { std::ofstream(probe) << "ok"; }
    if (ec || !std::filesystem::exists(probe)) throw OutputError("--snapshots " + dir_.string() + ": cannot write there");
    std::filesystem::remove(probe, ec);
}

void SnapshotSink::on_frame(const session::SessionFrame& f) {
    last_ = f;
    if (!f.result || !f.result->registered) return;
    if (f.result->pose_valid) return write(f, "registered");
    // A view the gate keeps refusing would otherwise write 45 pictures a second.
    const auto now = std::chrono::steady_clock::now();
    if (last_refusal_ && now - *last_refusal_ < std::chrono::seconds(1)) return;
    last_refusal_ = now;
    write(f, std::string("refused-") + reason_name(f.result->reason));
}

void SnapshotSink::on_status(const session::StatusEvent& status, std::uint64_t) {
    if (!last_ || !last_->result) return;
    if (const auto* s = std::get_if<session::StateChanged>(&status)) {
        // A registration's own state change is already in its picture.
        if (last_written_sequence_ == last_->result->frame_sequence) return;
        write(*last_, std::string("state-") + state_name(s->to));
    } else if (const auto* c = std::get_if<session::CommandApplied>(&status); c && c->command == session::Command::snapshot) {
        write(*last_, "request");
    }
}

void SnapshotSink::write(const session::SessionFrame& f, const std::string& why) {
    char name[64];
    std::snprintf(name, sizeof name, "%06llu-", static_cast<unsigned long long>(f.frame->sequence));
    const auto path = dir_ / (name + why + ".png");
    try {
        const auto png = encode_png(snapshot_picture(f, model_));
        write_file_atomically(path, [&](std::ostream& os) { os.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size())); });
        ++written_;
        last_written_sequence_ = f.frame->sequence;
        failed_ = false;
    } catch (const std::exception& e) {
        if (!failed_ && report_) report_(session::SessionError{"snapshot " + path.string() + " not written: " + e.what()});
        failed_ = true;  // said once per run of failures, not per picture
    }
}

}  // namespace easyreg::view
