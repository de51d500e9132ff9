#pragma once
// The events file beside a recording, `<REC>.events.jsonl`: one JSON object per line,
// {"before_frame": N, "event": {...}} — the session's input events, each before the record
// with index N, so a replay applies them where the server did (docs/recording.md, "Events").
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "easyreg/session/events.hpp"

namespace easyreg::session {

[[nodiscard]] std::filesystem::path events_path(const std::filesystem::path& recording);

struct RecordedEvent {
    std::uint64_t before_frame = 0;  ///< index of the first record after the event
    SessionEvent event;
};

[[nodiscard]] nlohmann::json event_to_json(const SessionEvent& event);
/// Throws std::invalid_argument naming what is wrong (unknown type or key, bad value).
[[nodiscard]] SessionEvent event_from_json(const nlohmann::json& j);

/// Reads `<REC>.events.jsonl`; an absent file is no events. A last line cut short (a crash)
/// is ignored; any other bad line is an InputError naming its line number.
[[nodiscard]] std::vector<RecordedEvent> read_events(const std::filesystem::path& recording);

}  // namespace easyreg::session
