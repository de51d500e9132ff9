#include "easyreg/io/mesh_io.hpp"

#include "easyreg/io/file_util.hpp"
#include "surface_parsers.hpp"

namespace easyreg {

SurfaceData read_surface(const std::filesystem::path& path) {
    const std::string ext = lower_extension(path);
    const std::string name = path.string();
    SurfaceData s;
    if (ext == ".pcd") {
        s = detail::read_pcd(read_file_bytes(path), name);  // same "no such file" message as the other formats
    } else {
        const auto bytes = read_file_bytes(path);
        if (bytes.empty()) throw InputError(name + ": file is empty");
        if (ext == ".ply") s = detail::parse_ply(bytes, name);
        else if (ext == ".stl") s = detail::parse_stl(bytes, name);
        else if (ext == ".obj") s = detail::parse_obj(bytes, name);
        else
            throw InputError(name + ": unsupported extension '" + ext +
                             "' (supported: .stl .ply .obj .pcd)");
    }
    if (s.cloud.empty()) throw InputError(name + ": has no vertices");
    // A NaN or infinite point or normal poisons every distance computed from it (sampling,
    // registration): refused here for every format, meshes and clouds alike.
    for (std::size_t i = 0; i < s.cloud.points.size(); ++i)
        if (!s.cloud.points[i].allFinite())
            throw InputError(name + ": vertex " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < s.cloud.normals.size(); ++i)
        if (!s.cloud.normals[i].allFinite())
            throw InputError(name + ": the normal of vertex " + std::to_string(i) + " is not finite");
    if (s.is_mesh()) {
        try {
            validate_mesh(s.mesh);
        } catch (const std::invalid_argument& e) {
            throw InputError(name + ": " + e.what());
        }
    }
    return s;
}

TriangleMesh read_mesh(const std::filesystem::path& path) {
    auto s = read_surface(path);
    if (!s.is_mesh()) throw InputError(path.string() + ": has no faces (a point cloud, not a mesh)");
    return std::move(s.mesh);
}

}  // namespace easyreg
