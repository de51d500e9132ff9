#include "token_options.hpp"

#include <cstdlib>
#include <fstream>

#include "cli_common.hpp"
#include "easyreg/core/errors.hpp"
#include "easyreg/net/token.hpp"

namespace easyreg::cli {

void add_token_options(CLI::App& cmd, TokenArgs& args, const std::string& what) {
    cmd.add_option("--token", args.token, what + " (visible in `ps`: prefer --token-file or $EASYREG_TOKEN)");
    cmd.add_option("--token-file", args.token_file, "read the token from this file's first line instead")
        ->check(CLI::ExistingFile);
}

std::string resolve_token(const TokenArgs& args, bool check_strength) {
    if (!args.token.empty() && !args.token_file.empty()) throw UsageError("give --token or --token-file, not both");
    std::string token = args.token;
    if (!args.token_file.empty()) {
        std::ifstream in(args.token_file);
        if (!in || !std::getline(in, token)) throw InputError(args.token_file + ": cannot read a token from it");
        if (!token.empty() && token.back() == '\r') token.pop_back();  // a file written on Windows
        if (token.empty()) throw InputError(args.token_file + ": its first line is empty");
    } else if (token.empty()) {
        if (const char* env = std::getenv("EASYREG_TOKEN")) token = env;
    }
    if (check_strength)
        if (auto problem = net::token_problem(token)) throw UsageError(*problem);
    return token;
}

}  // namespace easyreg::cli
