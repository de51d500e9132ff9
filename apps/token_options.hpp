#pragma once
// --token / --token-file / EASYREG_TOKEN: the shared secret, from where it is not shown in
// `ps` (a file, or the environment) as well as on the command line.
#include <CLI/CLI.hpp>
#include <string>

namespace easyreg::cli {

struct TokenArgs {
    std::string token, token_file;
};

/// Adds --token and --token-file; `what` says what the token is for (each command's help).
void add_token_options(CLI::App& cmd, TokenArgs& args, const std::string& what);

/// The token: --token-file's first line, else --token, else $EASYREG_TOKEN, else none.
/// Throws UsageError for both flags at once, an unreadable file (InputError) or, when
/// `check_strength`, a token the server would refuse (too short, white space).
[[nodiscard]] std::string resolve_token(const TokenArgs& args, bool check_strength);

}  // namespace easyreg::cli
