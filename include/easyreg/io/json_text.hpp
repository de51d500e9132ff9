#pragma once
// JSON text in and out, for text that comes from a user or a peer (files, metadata, messages):
// the one place EasyREG turns such text into nlohmann::json and back.
//  * Parsing bounds the nesting depth first. nlohmann's parser itself is iterative, but
//    copying, comparing and dumping a value recurse once per level, so 100,000 nested
//    brackets in a recording's metadata overflowed the stack of `inspect --json`.
//  * Dumping replaces invalid UTF-8 (a Latin-1 file name, binary metadata) with U+FFFD
//    instead of throwing nlohmann's type_error 316, which ended `simulate` and `inspect`
//    with an internal error.
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace easyreg {

/// Deepest nesting of arrays and objects accepted. EasyREG's own files nest at most about
/// 8 levels (a recording's metadata holding a scenario holding a pose).
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Throws InputError "<source>: JSON nested deeper than 64 levels (at byte N)" when `text`
/// opens more than kMaxJsonDepth arrays or objects at once (brackets inside strings do not
/// count). Linear, no allocation; says nothing about whether the text is otherwise valid.
void check_json_depth(std::string_view text, const std::string& source);

/// check_json_depth, then the parse. Throws InputError naming `source` for a syntax error or
/// too deep a nesting.
[[nodiscard]] nlohmann::json parse_json(std::string_view text, const std::string& source);

/// The same without exceptions: a discarded value (is_discarded()) for bad or too deep text.
[[nodiscard]] nlohmann::json parse_json_or_discarded(std::string_view text);

/// `j.dump(indent)`, invalid UTF-8 in strings replaced by U+FFFD instead of throwing.
[[nodiscard]] std::string dump_json(const nlohmann::json& j, int indent = -1);

}  // namespace easyreg
