#pragma once
// Reading surfaces (STL, PLY, OBJ meshes; PLY and PCD point clouds) and writing point clouds.
// Every reader throws easyreg::InputError with the file name and what is wrong with it.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "easyreg/core/errors.hpp"
#include "easyreg/core/mesh.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

/// A surface as read from disk: a mesh when the file has faces, else a point cloud.
struct SurfaceData {
    TriangleMesh mesh;   ///< polygons are fan-triangulated
    PointCloud cloud;    ///< vertices (and normals if the file has nx ny nz)
    [[nodiscard]] bool is_mesh() const { return !mesh.faces.empty(); }
};

/// By extension (case-insensitive): .stl (binary or ASCII), .ply (ASCII or binary, either
/// endianness), .obj, .pcd.
[[nodiscard]] SurfaceData read_surface(const std::filesystem::path& path);

[[nodiscard]] TriangleMesh read_mesh(const std::filesystem::path& path);  ///< must have faces

/// Binary little-endian PLY with float x y z (and nx ny nz when the cloud has normals).
/// Written to a temporary file and renamed, so a failure never leaves half a file.
void write_point_cloud_ply(const std::filesystem::path& path, const PointCloud& cloud,
                           const std::string& comment = {});

/// Reads a PLY point cloud (e.g. a prepared model); vertices and optional normals.
[[nodiscard]] PointCloud read_point_cloud_ply(const std::filesystem::path& path);

}  // namespace easyreg
