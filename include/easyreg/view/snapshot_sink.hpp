#pragma once
// `serve --snapshots DIR` / `replay --snapshots DIR`: a PNG of what the server saw at every
// registration (success or refusal: the refused candidate drawn in red, at most one refusal
// picture per second), every state change, and every COMMAND snapshot (docs/visual-check.md).
// Rendered on the sink's own thread, so pictures never slow tracking.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>

#include "easyreg/session/sink.hpp"
#include "easyreg/view/overlay.hpp"

namespace easyreg::view {

class SnapshotSink : public session::SessionSink {
public:
    /// Creates `dir` if needed and checks it can be written; throws OutputError naming it.
    /// `report` tells the session when a picture cannot be written.
    SnapshotSink(std::filesystem::path dir, const PointCloud& model,
                 std::function<void(session::StatusEvent)> report = {});
    void on_frame(const session::SessionFrame& frame) override;
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;
    [[nodiscard]] std::size_t written() const { return written_; }

private:
    void write(const session::SessionFrame& frame, const std::string& why);

    std::filesystem::path dir_;
    const PointCloud& model_;
    std::function<void(session::StatusEvent)> report_;
    std::optional<session::SessionFrame> last_;
    std::optional<std::uint64_t> last_written_sequence_;
    std::optional<std::chrono::steady_clock::time_point> last_refusal_;
    std::atomic<std::size_t> written_{0};
    bool failed_ = false;
};

}  // namespace easyreg::view
