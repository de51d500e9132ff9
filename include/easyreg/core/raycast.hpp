#pragma once
// Ray casting against a triangle mesh through a bounding-volume hierarchy. Used by the
// simulator to render depth, and by checks that ask "which surface does this ray hit".
#include <optional>
#include <vector>

#include "easyreg/core/mesh.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

struct RayHit {
    double t = 0.0;          ///< distance along the (unit) ray, mm
    int face = -1;
    Vec3 normal_unit;        ///< geometric normal of the face hit (outward winding)
};

class MeshRaycaster {
public:
    /// Builds the hierarchy once (median split, up to 4 triangles a leaf).
    explicit MeshRaycaster(const TriangleMesh& mesh);

    /// Nearest hit with t in (t_min, t_max) along origin + t * dir (dir unit length).
    [[nodiscard]] std::optional<RayHit> intersect(const Vec3& origin, const Vec3& dir,
                                                  double t_min = 1e-6,
                                                  double t_max = 1e30) const;
    /// Number of surface crossings along the whole ray (for inside/outside parity checks).
    [[nodiscard]] int count_crossings(const Vec3& origin, const Vec3& dir) const;
    [[nodiscard]] const Aabb& bounds() const { return nodes_.front().box; }

private:
    struct Node {
        Aabb box;
        int first = 0;   ///< leaf: first index into order_; inner: index of left child
        int count = 0;   ///< leaf: triangle count; inner: 0 (right child = left + 1)
    };
    void build(int node, int first, int count, const std::vector<Vec3>& centroids);
    [[nodiscard]] double triangle_hit(int i, const Vec3& origin, const Vec3& dir) const;
    template <typename Visit>
    void traverse(const Vec3& origin, const Vec3& dir, double t_max, Visit&& visit) const;

    std::vector<Eigen::Vector3d> v0_, e1_, e2_;  // per triangle, in BVH order
    std::vector<int> order_;                     // BVH slot -> face index
    std::vector<Node> nodes_;
};

}  // namespace easyreg
