#include "bench_common.hpp"

#include <algorithm>
#include <iostream>

#include "easyreg/errors.hpp"
#include "easyreg/file_util.hpp"
#include "easyreg/mesh_io.hpp"
#include "easyreg/model_prep.hpp"

namespace easyreg::cli {

std::vector<BenchMesh> load_bench_meshes(const std::vector<std::string>& inputs,
                                         std::vector<std::pair<std::string, std::string>>* skipped) {
    auto is_mesh = [](const std::filesystem::path& p) {
        const std::string ext = lower_extension(p);
        return ext == ".ply" || ext == ".stl" || ext == ".obj";
    };
    std::vector<std::filesystem::path> files;
    for (const auto& in : inputs) {
        if (std::filesystem::is_directory(in)) {
            for (const auto& e : std::filesystem::directory_iterator(in))
                if (is_mesh(e.path())) files.push_back(e.path());
        } else if (std::filesystem::is_regular_file(in) && is_mesh(in)) {
            files.emplace_back(in);
        } else {
            throw InputError(in + ": not a folder or a .ply/.stl/.obj mesh");
        }
    }
    std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.filename() < b.filename(); });
    std::vector<BenchMesh> out;
    for (const auto& f : files) {
        TriangleMesh mesh = read_mesh(f);
        if (auto msg = implausible_units_message(bounding_box(mesh.vertices), LengthUnit::millimetre)) {
            std::cerr << "skipping " << f.filename().string() << ": " << *msg << "\n";
            if (skipped) skipped->emplace_back(f.filename().string(), *msg);
            continue;
        }
        orient_outward(mesh);
        out.push_back({f.filename().string(), std::move(mesh)});
    }
    if (out.empty()) throw InputError("no usable mm meshes in the given --meshes");
    return out;
}

}  // namespace easyreg::cli
