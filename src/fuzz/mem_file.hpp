#pragma once
// The fuzz targets' stand-in for a file on disk: the parsers take paths, so each input is
// written to one in-memory file (memfd) that a fixed path in a private temporary folder links
// to. The link's name carries the extension (or suffix) the parser dispatches on; nothing is
// written to the disk or the repository.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace easyreg::fuzz {

class MemFile {
public:
    /// `name`: the file name the parser sees (e.g. "input.ply", "rec.ereg.events.jsonl").
    explicit MemFile(const std::string& name) {
        fd_ = ::memfd_create("easyreg_fuzz", 0);
        if (fd_ < 0) std::abort();
        dir_ = std::filesystem::temp_directory_path() / ("easyreg-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(dir_);
        path_ = dir_ / name;
        std::error_code ec;
        std::filesystem::remove(path_, ec);
        std::filesystem::create_symlink("/proc/self/fd/" + std::to_string(fd_), path_);
    }
    ~MemFile() {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
        ::close(fd_);
    }
    MemFile(const MemFile&) = delete;
    MemFile& operator=(const MemFile&) = delete;

    /// Replaces the file's contents with `data`; false when the write failed.
    bool set(const std::uint8_t* data, std::size_t size) {
        if (::ftruncate(fd_, 0) != 0) return false;
        std::size_t done = 0;
        while (done < size) {
            const ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
            if (n <= 0) return false;
            done += static_cast<std::size_t>(n);
        }
        return true;
    }
    [[nodiscard]] const std::filesystem::path& path() const { return path_; }
    [[nodiscard]] std::filesystem::path dir() const { return dir_; }

private:
    int fd_ = -1;
    std::filesystem::path dir_;
    std::filesystem::path path_;
};

}  // namespace easyreg::fuzz
