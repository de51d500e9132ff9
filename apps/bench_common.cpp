#include "bench_common.hpp"

#include <algorithm>
#include <iostream>

#include "easyreg/core/errors.hpp"
#include "easyreg/io/anatomy_io.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"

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
        try {
            out.push_back({f.filename().string(), load_anatomy_mesh(f)});
        } catch (const InputError& e) {
            std::cerr << "skipping " << f.filename().string() << ": " << e.what() << "\n";
            if (skipped) skipped->emplace_back(f.filename().string(), e.what());
        }
    }
    if (out.empty()) throw InputError("no usable mm meshes in the given --meshes");
    return out;
}

}  // namespace easyreg::cli
