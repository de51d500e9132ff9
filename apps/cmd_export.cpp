// easyreg export REC --frame N -o cloud.ply: one frame as a camera-frame point cloud.
#include <iostream>

#include "cli_common.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/recording.hpp"

namespace easyreg::cli {
namespace {

struct ExportArgs {
    std::string recording, hl2ss_calibration;
    std::string output;
    long long frame = 0;
    int stride = 1;
    bool normals = false;
};

/// Frame `index` of an hl2ss recorder file, with the device's calibration as its camera.
std::pair<Frame, std::shared_ptr<const CameraModel>> hl2ss_frame(const ExportArgs& a) {
    if (a.hl2ss_calibration.empty())
        throw UsageError(a.recording + " is an hl2ss recording: name the device's calibration folder with --hl2ss-calibration");
    const hl2ss::Calibration cal = hl2ss::load_calibration(a.hl2ss_calibration);
    hl2ss::RecordingReader reader(a.recording);
    long long index = 0;
    std::optional<hl2ss::AhatPacket> p;
    while ((p = reader.next()) && index < a.frame) ++index;
    if (!p)
        throw InputError(a.recording + ": has only " + std::to_string(index) + " complete packets; --frame " +
                         std::to_string(a.frame) + " does not exist");
    return {std::move(p->frame), cal.camera};
}

std::pair<Frame, std::shared_ptr<const CameraModel>> ereg_frame(const ExportArgs& a) {
    auto reader = std::make_shared<RecordingReader>(a.recording);
    long long index = 0;
    std::optional<RecordedFrame> rec;
    while ((rec = reader->next()) && index < a.frame) ++index;
    if (!rec)
        throw InputError(a.recording + ": has only " + std::to_string(index) +
                         " intact frames; --frame " + std::to_string(a.frame) + " does not exist");
    // The camera lives in the reader: keep the reader alive as long as the camera is used.
    return {std::move(rec->frame), std::shared_ptr<const CameraModel>(reader, &reader->camera())};
}

int run_export(const ExportArgs& a) {
    const auto [frame, camera] = hl2ss::looks_like_hl2ss_recording(a.recording) ? hl2ss_frame(a) : ereg_frame(a);
    FrameCloudParams params;
    params.pixel_stride = a.stride;
    params.compute_normals = a.normals;
    const FrameCloud fc = frame_to_cloud(frame, *camera, params);
    write_point_cloud_ply(a.output, fc.cloud,
                          "easyreg export: frame " + std::to_string(a.frame) + " (sequence " +
                              std::to_string(frame.sequence) + "), AHAT camera frame, mm");
    std::cout << "wrote " << a.output << ": " << fc.cloud.size() << " points (camera frame, mm)\n";
    return kOk;
}

}  // namespace

void register_export(CLI::App& app) {
    auto args = std::make_shared<ExportArgs>();
    auto* cmd = app.add_subcommand("export", "Write one frame of a recording as a point cloud (PLY)");
    cmd->add_option("recording", args->recording, "recording .ereg, or hl2ss's rm_depth_ahat.bin")->required()
        ->check(CLI::ExistingFile);
    cmd->add_option("--frame", args->frame, "frame index (0-based, among intact frames)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    cmd->add_option("-o,--output", args->output, "output .ply")->required();
    cmd->add_option("--stride", args->stride, "use every n-th pixel")->capture_default_str()
        ->check(CLI::Range(1, 64));
    cmd->add_flag("--normals", args->normals, "estimate normals from the pixel grid");
    cmd->add_option("--hl2ss-calibration", args->hl2ss_calibration,
                    "for an hl2ss recording (rm_depth_ahat.bin): the device's hl2ss calibration folder")
        ->check(CLI::ExistingDirectory);
    cmd->callback([args] { run_guarded("export", [&] { return run_export(*args); }); });
}

}  // namespace easyreg::cli
