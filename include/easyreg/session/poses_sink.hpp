#pragma once
// `replay --poses FILE.jsonl` (and any caller that wants the per-frame answers as text): one
// JSON object per processed frame with every field of the pipeline's FrameResult
// (docs/cli.md, "Poses JSONL").
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "easyreg/session/sink.hpp"

namespace easyreg::session {

/// Every FrameResult field; poses as 16 numbers (row-major 4x4, mm).
[[nodiscard]] nlohmann::json frame_result_to_json(const FrameResult& result);

class PosesJsonlSink : public SessionSink {
public:
    /// Creates (truncates) `path`; throws OutputError naming it when it cannot.
    explicit PosesJsonlSink(const std::filesystem::path& path);
    void on_frame(const SessionFrame& frame) override;
    void on_close() override;

private:
    std::filesystem::path path_;
    std::ofstream out_;
};

}  // namespace easyreg::session
