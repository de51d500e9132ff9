#pragma once
// The two kinds of failure a user can act on, kept apart so the CLI and the server can say
// which it was (and exit with a code that means it).
#include <stdexcept>

namespace easyreg {

/// Bad input data (missing, malformed, truncated, implausible): the message names the source
/// and the fault.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// An output could not be written (permissions, full disk): the message names the file.
class OutputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace easyreg
