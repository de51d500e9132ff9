// easyreg inspect REC [--json]: what a recording holds, and whether it is damaged.
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/io/recording_summary.hpp"

namespace easyreg::cli {
namespace {

struct InspectArgs {
    std::string recording;
    bool json = false;
    std::string hl2ss_calibration;
};

nlohmann::json to_json(const RecordingSummary& s) {
    nlohmann::json meta = parse_json_or_discarded(s.metadata_json);
    if (meta.is_discarded()) meta = s.metadata_json;
    return {{"frames", s.frames},
            {"duration_s", s.duration_s},
            {"fps", s.fps},
            {"has_ground_truth", s.frames > 0 && s.frames_with_ground_truth == s.frames},
            {"frames_with_ground_truth", s.frames_with_ground_truth},
            {"frames_with_rig_pose", s.frames_with_rig_pose},
            {"valid_pixel_fraction", s.valid_pixel_fraction},
            {"valid_fraction_of_illuminated", s.valid_fraction_of_illuminated},
            {"low_signal_fraction", s.low_signal_fraction},
            {"depth_min_mm", s.depth_min_mm},
            {"depth_max_mm", s.depth_max_mm},
            {"sequence_gaps", s.sequence_gaps},
            {"damaged_tail", s.damage.truncated_tail},
            {"damaged_tail_bytes", s.damage.tail_bytes},
            {"corrupt_records", s.damage.corrupt_records},
            {"damage", s.damage.describe()},
            {"camera", {{"kind", s.camera_kind}, {"width", s.camera_width}, {"height", s.camera_height}}},
            {"metadata", meta}};
}

int run_inspect(const InspectArgs& a) {
    if (hl2ss::looks_like_hl2ss_recording(a.recording) && a.hl2ss_calibration.empty())
        throw UsageError(a.recording + " is an hl2ss recording: name the device's calibration folder with --hl2ss-calibration");
    const RecordingSummary s = hl2ss::looks_like_hl2ss_recording(a.recording)
                                   ? summarize_hl2ss_recording(a.recording, a.hl2ss_calibration)
                                   : summarize_recording(a.recording);
    if (a.json) {
        std::cout << dump_json(to_json(s), 2) << "\n";
        return kOk;
    }
    std::cout << a.recording << "\n"
              << "  camera        " << s.camera_kind << " " << s.camera_width << "x" << s.camera_height << "\n"
              << "  frames        " << s.frames << " over " << s.duration_s << " s (" << s.fps << " fps)\n"
              << "  valid pixels  " << 100.0 * s.valid_pixel_fraction << " % of the image, "
              << 100.0 * s.valid_fraction_of_illuminated << " % of the illuminated circle\n"
              << "  low signal    " << 100.0 * s.low_signal_fraction << " % of the image\n"
              << "  depth range   " << s.depth_min_mm << " .. " << s.depth_max_mm << " mm\n"
              << "  ground truth  " << s.frames_with_ground_truth << " of " << s.frames << " frames\n"
              << "  head pose     " << s.frames_with_rig_pose << " of " << s.frames << " frames\n"
              << "  sequence gaps " << s.sequence_gaps << " frames missing\n"
              << "  damage        " << s.damage.describe() << "\n";
    return kOk;
}

}  // namespace

void register_inspect(CLI::App& app) {
    auto args = std::make_shared<InspectArgs>();
    auto* cmd = app.add_subcommand("inspect", "Summarise an .ereg recording (frames, rate, valid "
                                              "pixels, depth range, ground truth, damage)");
    cmd->add_option("recording", args->recording, "recording .ereg, or hl2ss's rm_depth_ahat.bin")->required()
        ->check(CLI::ExistingFile);
    cmd->add_flag("--json", args->json, "print one JSON object (keys: docs/recording.md)");
    cmd->add_option("--hl2ss-calibration", args->hl2ss_calibration,
                    "for an hl2ss recording (rm_depth_ahat.bin): the device's hl2ss calibration folder")
        ->check(CLI::ExistingDirectory);
    cmd->callback([args] { run_guarded("inspect", [&] { return run_inspect(*args); }); });
}

}  // namespace easyreg::cli
