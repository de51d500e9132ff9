#pragma once
// Paths and small helpers shared by the test suites.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "easyreg/io/camera_io.hpp"
#include "easyreg/core/mesh.hpp"

namespace easyreg::test {

/// A file in ../shared/data (real CT/MRI meshes, the AHAT table). Missing data is a failure,
/// not a skip: CI always has it, and a silently skipped accuracy test proves nothing.
inline std::filesystem::path shared_data(const std::string& name) {
    const std::filesystem::path p = std::filesystem::path(EASYREG_SHARED_DATA_DIR) / name;
    if (!std::filesystem::exists(p))
        ADD_FAILURE() << "shared test data missing: " << p
                      << " (configure with -DEASYREG_SHARED_DATA_DIR=...)";
    return p;
}

inline std::filesystem::path bundled_data(const std::string& name) {
    return std::filesystem::path(EASYREG_SOURCE_DATA_DIR) / name;
}

/// The real AHAT unit-ray table, loaded once for the whole test binary.
inline const CameraModel& ahat_camera() {
    static const std::unique_ptr<CameraModel> cam = load_camera(shared_data("ahat/ahat_lut_sttar.npy"));
    return *cam;
}

/// A scratch directory removed when the test ends.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = std::filesystem::temp_directory_path() /
                ("easyreg_test_" + std::to_string(rd()) + std::to_string(rd()));
        std::filesystem::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
    [[nodiscard]] const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

/// A square (two triangles) of half-size `half_mm` in the model frame's z = 0 plane, normal +z.
inline TriangleMesh square_mesh(double half_mm) {
    TriangleMesh m;
    m.vertices = {{-half_mm, -half_mm, 0}, {half_mm, -half_mm, 0}, {half_mm, half_mm, 0}, {-half_mm, half_mm, 0}};
    m.faces = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

/// `p` in single quotes, for a shell command line.
inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

#ifdef EASYREG_BINARY
/// What `easyreg ARGS` printed (stdout and stderr together) and its exit code (-1: killed).
struct CliRun {
    int code = -1;
    std::string out;
};

inline CliRun run_cli(const std::string& args) {
    CliRun r;
    const std::string cmd = std::string(EASYREG_BINARY) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf;
    std::size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}
#endif

}  // namespace easyreg::test
