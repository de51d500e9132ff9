#pragma once
// Triangle meshes (segmented CT/MRI surfaces), mm, and the geometry the model preparation and
// the simulator need from them.
#include <Eigen/Core>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

struct TriangleMesh {
    std::vector<Vec3> vertices;
    std::vector<Eigen::Vector3i> faces;  ///< vertex indices, counter-clockwise = outward

    [[nodiscard]] Vec3 face_normal_unnormalized(std::size_t f) const {  // length = 2 * area
        const auto& t = faces[f];
        return (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    }
};

/// Throws std::invalid_argument naming the first face with an out-of-range index.
void validate_mesh(const TriangleMesh& mesh);

[[nodiscard]] double surface_area(const TriangleMesh& mesh);

/// Makes the winding consistent within each connected component (neighbouring faces traverse
/// their shared edge in opposite directions), then flips any component whose signed volume
/// about its own centroid is negative, so normals point outward. Works on open shells (a face
/// crop) as well as closed surfaces. Returns the number of faces flipped.
std::size_t orient_outward(TriangleMesh& mesh);

/// Scales every vertex (unit conversion).
void scale_mesh(TriangleMesh& mesh, double factor);

/// Generalised winding number of the mesh about p: ~1 inside a closed outward mesh, ~0
/// outside. Slow (every face); for tests and checks, not per-frame work.
[[nodiscard]] double winding_number(const TriangleMesh& mesh, const Vec3& p);

}  // namespace easyreg
