#include "easyreg/net/token.hpp"

#include <algorithm>

namespace easyreg::net {

std::optional<std::string> token_problem(const std::string& token) {
    if (token.empty()) return std::nullopt;
    const auto is_space = [](unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
    if (std::all_of(token.begin(), token.end(), [&](char c) { return is_space(static_cast<unsigned char>(c)); }))
        return "the token is only white space";
    if (is_space(static_cast<unsigned char>(token.front())) || is_space(static_cast<unsigned char>(token.back())))
        return "the token starts or ends with white space (a copy-paste slip?)";
    if (std::any_of(token.begin(), token.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }))
        return "the token holds control characters";
    if (token.size() < kMinTokenBytes)
        return "the token has " + std::to_string(token.size()) + " characters; at least " + std::to_string(kMinTokenBytes) +
               " are needed";
    return std::nullopt;
}

}  // namespace easyreg::net
