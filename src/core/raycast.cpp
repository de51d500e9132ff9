#include "easyreg/core/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace easyreg {
namespace {

// Slab test; returns the entry distance or +inf when the ray misses the box before t_max.
double box_entry(const Aabb& b, const Vec3& o, const Vec3& inv_d, double t_max) {
    double t0 = 0.0, t1 = t_max;
    for (int a = 0; a < 3; ++a) {
        double n = (b.min[a] - o[a]) * inv_d[a];
        double f = (b.max[a] - o[a]) * inv_d[a];
        if (n > f) std::swap(n, f);
        t0 = n > t0 ? n : t0;
        t1 = f < t1 ? f : t1;
        if (t0 > t1) return std::numeric_limits<double>::infinity();
    }
    return t0;
}

}  // namespace

MeshRaycaster::MeshRaycaster(const TriangleMesh& mesh) {
    if (mesh.faces.empty()) throw std::invalid_argument("cannot ray-cast a mesh with no faces");
    const int n = static_cast<int>(mesh.faces.size());
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0);
    std::vector<Vec3> centroids(n);
    for (int f = 0; f < n; ++f) {
        const auto& t = mesh.faces[f];
        centroids[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    }
    nodes_.reserve(2 * n / 4 + 2);
    // Boxes need the triangles; keep them in original order until the build has permuted order_.
    v0_.resize(n);
    e1_.resize(n);
    e2_.resize(n);
    for (int f = 0; f < n; ++f) {
        const auto& t = mesh.faces[f];
        v0_[f] = mesh.vertices[t[0]];
        e1_[f] = mesh.vertices[t[1]] - mesh.vertices[t[0]];
        e2_[f] = mesh.vertices[t[2]] - mesh.vertices[t[0]];
    }
    nodes_.emplace_back();
    build(0, 0, n, centroids);
    // Store the triangles in BVH order so a leaf's triangles are contiguous in memory.
    std::vector<Eigen::Vector3d> v0(n), e1(n), e2(n);
    for (int i = 0; i < n; ++i) {
        v0[i] = v0_[order_[i]];
        e1[i] = e1_[order_[i]];
        e2[i] = e2_[order_[i]];
    }
    v0_.swap(v0);
    e1_.swap(e1);
    e2_.swap(e2);
}

void MeshRaycaster::build(int node, int first, int count, const std::vector<Vec3>& centroids) {
    Aabb box, cbox;
    for (int i = first; i < first + count; ++i) {
        const int f = order_[i];
        box.extend(v0_[f]);
        box.extend(v0_[f] + e1_[f]);
        box.extend(v0_[f] + e2_[f]);
        cbox.extend(centroids[f]);
    }
    nodes_[node].box = box;
    const Vec3 extent = cbox.size();
    int axis = 0;
    extent.maxCoeff(&axis);
    if (count <= 4 || extent[axis] <= 0.0) {
        nodes_[node].first = first;
        nodes_[node].count = count;
        return;
    }
    const int mid = first + count / 2;
    std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                     [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
    const int left = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[node].first = left;
    nodes_[node].count = 0;
    build(left, first, mid - first, centroids);
    build(left + 1, mid, first + count - mid, centroids);
}

double MeshRaycaster::triangle_hit(int i, const Vec3& o, const Vec3& d) const {
    // Moller-Trumbore; returns the ray distance, or -1 for a miss.
    const Vec3 p = d.cross(e2_[i]);
    const double det = e1_[i].dot(p);
    if (std::abs(det) < 1e-14) return -1.0;
    const double inv = 1.0 / det;
    const Vec3 s = o - v0_[i];
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) return -1.0;
    const Vec3 q = s.cross(e1_[i]);
    const double v = d.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) return -1.0;
    return e2_[i].dot(q) * inv;
}

template <typename Visit>
void MeshRaycaster::traverse(const Vec3& o, const Vec3& d, double t_max, Visit&& visit) const {
    const Vec3 inv_d(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
    int stack[128];
    int top = 0;
    if (box_entry(nodes_[0].box, o, inv_d, t_max) == std::numeric_limits<double>::infinity()) return;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        if (node.count > 0) {
            for (int i = node.first; i < node.first + node.count; ++i) t_max = visit(i, t_max);
            continue;
        }
        const int l = node.first, r = node.first + 1;
        const double tl = box_entry(nodes_[l].box, o, inv_d, t_max);
        const double tr = box_entry(nodes_[r].box, o, inv_d, t_max);
        // Push the far child first so the near one is visited first and shrinks t_max.
        const bool hl = tl != std::numeric_limits<double>::infinity();
        const bool hr = tr != std::numeric_limits<double>::infinity();
        if (hl && hr) {
            stack[top++] = tl < tr ? r : l;
            stack[top++] = tl < tr ? l : r;
        } else if (hl) {
            stack[top++] = l;
        } else if (hr) {
            stack[top++] = r;
        }
    }
}

std::optional<RayHit> MeshRaycaster::intersect(const Vec3& o, const Vec3& d, double t_min,
                                               double t_max) const {
    int best = -1;
    double best_t = t_max;
    traverse(o, d, t_max, [&](int i, double tmax) {
        const double t = triangle_hit(i, o, d);
        if (t > t_min && t < tmax) {
            best = i;
            best_t = t;
            return t;
        }
        return tmax;
    });
    if (best < 0) return std::nullopt;
    RayHit hit;
    hit.t = best_t;
    hit.face = order_[best];
    hit.normal_unit = e1_[best].cross(e2_[best]).normalized();
    return hit;
}

int MeshRaycaster::count_crossings(const Vec3& o, const Vec3& d) const {
    int n = 0;
    traverse(o, d, 1e30, [&](int i, double tmax) {
        if (triangle_hit(i, o, d) > 1e-9) ++n;
        return tmax;
    });
    return n;
}

}  // namespace easyreg
