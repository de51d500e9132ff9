// easyreg export REC --frame N -o cloud.ply: one frame as a camera-frame point cloud.
#include <iostream>

#include "cli_common.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/io/recording.hpp"

namespace easyreg::cli {
namespace {

struct ExportArgs {
    std::string recording;
    std::string output;
    long long frame = 0;
    int stride = 1;
    bool normals = false;
};

int run_export(const ExportArgs& a) {
    RecordingReader reader(a.recording);
    long long index = 0;
    std::optional<RecordedFrame> rec;
    while ((rec = reader.next()) && index < a.frame) ++index;
    if (!rec)
        throw InputError(a.recording + ": has only " + std::to_string(index) +
                         " intact frames; --frame " + std::to_string(a.frame) + " does not exist");
    FrameCloudParams params;
    params.pixel_stride = a.stride;
    params.compute_normals = a.normals;
    const FrameCloud fc = frame_to_cloud(rec->frame, reader.camera(), params);
    write_point_cloud_ply(a.output, fc.cloud,
                          "easyreg export: frame " + std::to_string(a.frame) + " (sequence " +
                              std::to_string(rec->frame.sequence) + "), AHAT camera frame, mm");
    std::cout << "wrote " << a.output << ": " << fc.cloud.size() << " points (camera frame, mm)\n";
    return kOk;
}

}  // namespace

void register_export(CLI::App& app) {
    auto args = std::make_shared<ExportArgs>();
    auto* cmd = app.add_subcommand("export", "Write one frame of a recording as a point cloud (PLY)");
    cmd->add_option("recording", args->recording, "recording .ereg")->required()->check(CLI::ExistingFile);
    cmd->add_option("--frame", args->frame, "frame index (0-based, among intact frames)")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    cmd->add_option("-o,--output", args->output, "output .ply")->required();
    cmd->add_option("--stride", args->stride, "use every n-th pixel")->capture_default_str()
        ->check(CLI::Range(1, 64));
    cmd->add_flag("--normals", args->normals, "estimate normals from the pixel grid");
    cmd->callback([args] { run_guarded("export", [&] { return run_export(*args); }); });
}

}  // namespace easyreg::cli
