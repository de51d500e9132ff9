// easyreg prepare MESH -o MODEL.ply: CT/MRI surface -> evenly sampled model cloud with normals.
#include <unistd.h>

#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"

namespace easyreg::cli {
namespace {

struct PrepareArgs {
    std::string mesh;
    std::string output;
    int points = 5000;
    std::string units = "mm";
    std::uint64_t seed = 1;
};

int run_prepare(const PrepareArgs& a) {
    const LengthUnit unit = a.units == "m" ? LengthUnit::metre : LengthUnit::millimetre;
    SurfaceData surface = read_surface(a.mesh);
    const Aabb box_in_unit = bounding_box(surface.cloud.points);
    if (auto msg = implausible_units_message(box_in_unit, unit))
        throw InputError(a.mesh + ": " + *msg);

    SamplingParams params;
    params.points = a.points;
    params.seed = a.seed;
    // Thinning is the long step (seconds for 10^5 points): on a terminal, say how far it is.
    const bool tty = isatty(STDERR_FILENO);
    int shown = -1;
    if (tty)
        params.progress = [&shown](std::size_t done, std::size_t total) {
            const int percent = static_cast<int>(100 * done / total);
            if (percent == shown) return;
            shown = percent;
            std::cerr << "\rthinning to " << total << " points: " << percent << " %" << (done == total ? "\n" : "")
                      << std::flush;
        };
    PreparedModel model;
    const bool from_mesh = surface.is_mesh();
    if (from_mesh) {
        scale_mesh(surface.mesh, to_mm_factor(unit));
        model = prepare_model_from_mesh(std::move(surface.mesh), params);
    } else {
        for (auto& p : surface.cloud.points) p *= to_mm_factor(unit);
        model = prepare_model_from_cloud(surface.cloud, params);
    }
    const Aabb box = bounding_box(model.cloud.points);
    std::ostringstream comment;
    comment << "easyreg prepare: " << std::filesystem::path(a.mesh).filename().string() << ", "
            << model.cloud.size() << " points, spacing " << model.spacing_mm << " mm, units mm";
    write_point_cloud_ply(a.output, model.cloud, comment.str());

    const Vec3 size = box.size();
    std::cout << "prepared " << a.output << ": " << model.cloud.size() << " points with outward normals\n"
              << "  source       " << a.mesh << (from_mesh ? " (mesh)" : " (point cloud)") << "\n"
              << "  size         " << size.x() << " x " << size.y() << " x " << size.z() << " mm\n"
              << "  spacing      " << model.spacing_mm << " mm between neighbouring points\n";
    if (model.surface_area_mm2 > 0)
        std::cout << "  surface area " << model.surface_area_mm2 / 100.0 << " cm^2\n"
                  << "  re-oriented  " << model.faces_flipped << " faces to point outward\n";
    if (static_cast<int>(model.cloud.size()) < a.points)
        std::cout << "  note: the input has only " << model.cloud.size() << " points\n";
    return kOk;
}

}  // namespace

void register_prepare(CLI::App& app) {
    auto args = std::make_shared<PrepareArgs>();
    auto* cmd = app.add_subcommand(
        "prepare", "Turn a segmented CT/MRI surface (STL/PLY/OBJ mesh or PCD) into a model point "
                   "cloud (PLY, mm, outward normals) for registration");
    cmd->add_option("mesh", args->mesh, "input surface: .stl .ply .obj (mesh) or .pcd (cloud with normals)")
        ->required()->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", args->output, "output model .ply")->required();
    cmd->add_option("--points", args->points, "points in the model")->capture_default_str()
        ->check(CLI::Range(100, 1000000));
    cmd->add_option("--units", args->units, "length unit of the input file")->capture_default_str()
        ->check(CLI::IsMember({"mm", "m"}));
    cmd->add_option("--seed", args->seed, "sampling seed (the result is deterministic)")->capture_default_str();
    cmd->callback([args] { run_guarded("prepare", [&] { return run_prepare(*args); }); });
}

}  // namespace easyreg::cli
