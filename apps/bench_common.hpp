#pragma once
// Pieces every `easyreg bench …` command shares: statistics and the anatomy mesh list.
#include <filesystem>
#include <string>
#include <vector>

#include "easyreg/core/mesh.hpp"
#include "easyreg/core/stats.hpp"

namespace easyreg::cli {

using easyreg::median;
using easyreg::quantile;

struct BenchMesh {
    std::string name;      ///< file name
    TriangleMesh mesh;     ///< model frame, mm, oriented outward
};

/// Every .ply/.stl/.obj in `folder_or_files` (folders, or single files), sorted by name. A mesh
/// whose size says it is not in mm is skipped with a message on stderr (recorded in
/// `skipped`); none at all is an InputError.
[[nodiscard]] std::vector<BenchMesh> load_bench_meshes(const std::vector<std::string>& folder_or_files,
                                                       std::vector<std::pair<std::string, std::string>>* skipped);

}  // namespace easyreg::cli
