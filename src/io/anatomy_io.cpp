#include "easyreg/io/anatomy_io.hpp"

#include "easyreg/core/errors.hpp"
#include "easyreg/io/mesh_io.hpp"

namespace easyreg {

TriangleMesh load_anatomy_mesh(const std::filesystem::path& path, LengthUnit unit) {
    TriangleMesh mesh = read_mesh(path);
    if (auto msg = implausible_units_message(bounding_box(mesh.vertices), unit))
        throw InputError(path.string() + ": " + *msg);
    scale_mesh(mesh, to_mm_factor(unit));
    orient_outward(mesh);
    return mesh;
}

PointCloud load_model_cloud(const std::filesystem::path& path) {
    SurfaceData surface = read_surface(path);
    if (surface.is_mesh()) {
        if (auto msg = implausible_units_message(bounding_box(surface.mesh.vertices), LengthUnit::millimetre))
            throw InputError(path.string() + ": " + *msg);
        orient_outward(surface.mesh);
        return prepare_model_from_mesh(std::move(surface.mesh)).cloud;
    }
    if (!surface.cloud.has_normals())
        throw InputError(path.string() +
                         ": a point cloud without normals; prepare the model first (easyreg prepare MESH -o MODEL.ply)");
    if (auto msg = implausible_units_message(bounding_box(surface.cloud.points), LengthUnit::millimetre))
        throw InputError(path.string() + ": " + *msg);
    if (surface.cloud.size() < 100)
        throw InputError(path.string() + ": only " + std::to_string(surface.cloud.size()) + " points (a model needs at least 100)");
    return surface.cloud;
}

}  // namespace easyreg
