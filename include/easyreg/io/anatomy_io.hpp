#pragma once
// Loading the anatomy the commands work on, one way for all of them: a CT/MRI surface mesh
// in mm (or metres, scaled), its units checked and its normals oriented outward; or the
// prepared model cloud `easyreg prepare` writes.
#include <filesystem>

#include "easyreg/core/mesh.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

/// The mesh in mm, oriented outward. Throws InputError naming the file when it cannot be
/// read or its size says it is not in `unit`.
[[nodiscard]] TriangleMesh load_anatomy_mesh(const std::filesystem::path& path, LengthUnit unit = LengthUnit::millimetre);

/// The model to register: a prepared model cloud (PLY with normals) or a mesh, prepared on
/// the fly (mm). Throws InputError naming the file and what is wrong (no normals: prepare it).
[[nodiscard]] PointCloud load_model_cloud(const std::filesystem::path& path);

}  // namespace easyreg
