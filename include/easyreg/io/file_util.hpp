#pragma once
// Small file helpers shared by the readers and writers.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace easyreg {

/// Whole file as bytes; throws InputError naming the file when it cannot be read.
[[nodiscard]] std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path);

/// Writes through `write` into `path`.tmp, flushes, then renames over `path`: a reader never
/// sees half a file, and a failure leaves any previous file untouched. Throws
/// OutputError naming the file on failure.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

/// Runs `write(temporary_path)` and renames the file onto `path` only when it returned: a
/// failed run leaves no half-written file (and removes its temporary).
void write_via_temporary(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& write);

[[nodiscard]] std::string lower_extension(const std::filesystem::path& path);

}  // namespace easyreg
