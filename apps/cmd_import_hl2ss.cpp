// easyreg import-hl2ss rm_depth_ahat.bin --calibration DIR -o REC.ereg: an hl2ss recording
// (and the device's hl2ss calibration folder) as an EasyREG recording, frame for frame.
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct ImportArgs {
    std::string input, calibration, output;
};

int run_import(const ImportArgs& a) {
    const hl2ss::Calibration cal = hl2ss::load_calibration(a.calibration);
    hl2ss::RecordingReader reader(a.input);
    const auto& c = reader.config();
    nlohmann::json options = nlohmann::json::array();
    for (const auto& [k, v] : c.options) options.push_back({k, v});
    const nlohmann::json meta = {
        {"source", "easyreg import-hl2ss " EASYREG_VERSION_STRING},
        {"hl2ss", {{"file", std::filesystem::path(a.input).filename().string()},
                   {"user_data", reader.user_data()},
                   {"mode", c.mode}, {"divisor", c.divisor}, {"profile_z", c.profile_z}, {"profile_ab", c.profile_ab},
                   {"bitrate", c.bitrate}, {"options", options}}},
        {"T_rig_camera", pose_to_json(cal.T_rig_camera)}};
    std::uint64_t frames = 0, without_pose = 0;
    write_via_temporary(a.output, [&](const std::filesystem::path& tmp) {
        // The recorder's user data is free bytes: anything not UTF-8 is replaced, never fatal.
        RecordingWriter writer(tmp, *cal.camera, dump_json(meta));
        while (auto p = reader.next()) {
            without_pose += !p->frame.T_world_rig.has_value();
            writer.append(p->frame);
            ++frames;
        }
        writer.close();
    });
    if (reader.truncated())
        spdlog::warn("{}: the file ends inside a packet (the recorder was stopped mid-write); the {} complete packets "
                     "before it were imported", a.input, frames);
    std::cout << "imported " << frames << " frames (" << without_pose << " without a rig pose) to " << a.output << "\n";
    return frames > 0 ? kOk : kFailed;
}

}  // namespace

void register_import_hl2ss(CLI::App& app) {
    auto args = std::make_shared<ImportArgs>();
    auto* cmd = app.add_subcommand("import-hl2ss", "Convert an hl2ss recording of the AHAT stream (rm_depth_ahat.bin, "
                                                   "lossless profile) to an EasyREG .ereg recording (docs/hl2ss.md)");
    cmd->add_option("recording", args->input, "hl2ss's rm_depth_ahat.bin")->required()->check(CLI::ExistingFile);
    cmd->add_option("--calibration", args->calibration, "the device's hl2ss calibration folder (holding rm_depth_ahat/)")
        ->required()->check(CLI::ExistingDirectory);
    cmd->add_option("-o,--output", args->output, "the .ereg to write")->required();
    cmd->callback([args] { run_guarded("import-hl2ss", [&] { return run_import(*args); }); });
}

}  // namespace easyreg::cli
