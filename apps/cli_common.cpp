#include "cli_common.hpp"

#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <iostream>

#include "easyreg/io/camera_io.hpp"
#include "easyreg/core/errors.hpp"

namespace easyreg::cli {

namespace {
int g_exit_code = kOk;

int report(const std::string& command, const std::exception& e, int code) {
    std::cerr << "easyreg " << command << ": error: " << e.what() << "\n";
    return code;
}

int guarded(const std::string& command, const std::function<int()>& body) {
    try {
        return body();
    } catch (const UsageError& e) {
        return report(command, e, kUsage);
    } catch (const InputError& e) {
        return report(command, e, kBadInput);
    } catch (const std::invalid_argument& e) {  // parameters the core refused
        return report(command, e, kBadInput);
    } catch (const OutputError& e) {
        return report(command, e, kOutputError);
    } catch (const std::exception& e) {
        std::cerr << "easyreg " << command << ": internal error: " << e.what() << "\n";
        return kFailed;
    }
}
}  // namespace

void run_guarded(const std::string& command, const std::function<int()>& body) {
    g_exit_code = guarded(command, body);
}

int recorded_exit_code() { return g_exit_code; }

std::filesystem::path bundled_data_dir() {
    // Installed layout first (<prefix>/bin/easyreg -> <prefix>/share/easyreg), then the tree.
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const auto share = exe.parent_path().parent_path() / "share" / "easyreg";
        if (std::filesystem::exists(share / "ahat", ec)) return share;
    }
    return EASYREG_SOURCE_DATA_DIR;
}

std::unique_ptr<CameraModel> load_camera_or_default(const std::string& camera_path) {
    if (!camera_path.empty()) return load_camera(camera_path);
    const auto table = bundled_data_dir() / "ahat" / "ahat_lut_sttar.npy";
    spdlog::debug("camera: bundled AHAT unit-ray table {}", table.string());
    return load_camera(table);
}

}  // namespace easyreg::cli
