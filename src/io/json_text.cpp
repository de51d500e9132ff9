#include "easyreg/io/json_text.hpp"

#include "easyreg/core/errors.hpp"

namespace easyreg {
namespace {

/// The byte offset at which `text` first nests deeper than kMaxJsonDepth, or npos.
std::size_t too_deep_at(std::string_view text) {
    std::size_t depth = 0;
    bool in_string = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (in_string) {
            if (c == '\\') ++i;  // the escaped character cannot end the string
            else if (c == '"') in_string = false;
            continue;
        }
        if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > kMaxJsonDepth) return i;
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return std::string_view::npos;
}

}  // namespace

void check_json_depth(std::string_view text, const std::string& source) {
    const std::size_t at = too_deep_at(text);
    if (at != std::string_view::npos)
        throw InputError(source + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                         " levels (at byte " + std::to_string(at) + ")");
}

nlohmann::json parse_json(std::string_view text, const std::string& source) {
    check_json_depth(text, source);
    try {
        return nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::exception& e) {
        throw InputError(source + ": not valid JSON: " + e.what());
    }
}

nlohmann::json parse_json_or_discarded(std::string_view text) {
    if (too_deep_at(text) != std::string_view::npos) return nlohmann::json(nlohmann::json::value_t::discarded);
    return nlohmann::json::parse(text.begin(), text.end(), nullptr, false);
}

std::string dump_json(const nlohmann::json& j, int indent) {
    return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace easyreg
