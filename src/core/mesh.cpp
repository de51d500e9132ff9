#include "easyreg/core/mesh.hpp"

#include <cmath>
#include <queue>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace easyreg {
namespace {

std::uint64_t edge_key(int a, int b) {
    const auto lo = static_cast<std::uint64_t>(std::min(a, b));
    const auto hi = static_cast<std::uint64_t>(std::max(a, b));
    return (hi << 32) | lo;
}

// Faces sharing each undirected edge.
std::unordered_map<std::uint64_t, std::vector<int>> edge_faces(const TriangleMesh& mesh) {
    std::unordered_map<std::uint64_t, std::vector<int>> map;
    map.reserve(mesh.faces.size() * 2);
    for (int f = 0; f < static_cast<int>(mesh.faces.size()); ++f)
        for (int k = 0; k < 3; ++k)
            map[edge_key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])].push_back(f);
    return map;
}

// True when face f walks the directed edge a->b.
bool walks(const Eigen::Vector3i& t, int a, int b) {
    for (int k = 0; k < 3; ++k)
        if (t[k] == a && t[(k + 1) % 3] == b) return true;
    return false;
}

}  // namespace

void validate_mesh(const TriangleMesh& mesh) {
    const auto n = static_cast<int>(mesh.vertices.size());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
        for (int k = 0; k < 3; ++k)
            if (mesh.faces[f][k] < 0 || mesh.faces[f][k] >= n)
                throw std::invalid_argument("face " + std::to_string(f) + " refers to vertex " +
                                            std::to_string(mesh.faces[f][k]) + " but the mesh has " +
                                            std::to_string(n) + " vertices");
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
        if (!mesh.vertices[i].allFinite())
            throw std::invalid_argument("vertex " + std::to_string(i) + " is not finite");
}

double surface_area(const TriangleMesh& mesh) {
    double a = 0.0;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
        a += 0.5 * mesh.face_normal_unnormalized(f).norm();
    return a;
}

std::size_t orient_outward(TriangleMesh& mesh) {
    const auto edges = edge_faces(mesh);
    std::vector<int> comp(mesh.faces.size(), -1);
    std::vector<char> flipped(mesh.faces.size(), 0);
    auto flip = [&](int f) {
        std::swap(mesh.faces[f][1], mesh.faces[f][2]);
        flipped[f] ^= 1;
    };
    int ncomp = 0;
    for (int seed = 0; seed < static_cast<int>(mesh.faces.size()); ++seed) {
        if (comp[seed] >= 0) continue;
        std::queue<int> q;
        q.push(seed);
        comp[seed] = ncomp;
        while (!q.empty()) {
            const int f = q.front();
            q.pop();
            for (int k = 0; k < 3; ++k) {
                const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
                const auto& shared = edges.at(edge_key(a, b));
                if (shared.size() != 2) continue;  // boundary or non-manifold: no constraint
                const int g = shared[0] == f ? shared[1] : shared[0];
                if (comp[g] >= 0) continue;
                if (walks(mesh.faces[g], a, b)) flip(g);  // must walk b->a to agree with f
                comp[g] = ncomp;
                q.push(g);
            }
        }
        ++ncomp;
    }
    // Components reached only through non-manifold edges are separate seeds above; each
    // component now decides its outward side by its signed volume about its centroid.
    std::vector<Vec3> centroid(ncomp, Vec3::Zero());
    std::vector<double> weight(ncomp, 0.0), volume(ncomp, 0.0);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        const auto& t = mesh.faces[f];
        const double a = 0.5 * mesh.face_normal_unnormalized(f).norm();
        centroid[comp[f]] += a * (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
        weight[comp[f]] += a;
    }
    for (int c = 0; c < ncomp; ++c)
        if (weight[c] > 0) centroid[c] /= weight[c];
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        const auto& t = mesh.faces[f];
        const Vec3& c = centroid[comp[f]];
        volume[comp[f]] +=
            (mesh.vertices[t[0]] - c).dot((mesh.vertices[t[1]] - c).cross(mesh.vertices[t[2]] - c));
    }
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
        if (volume[comp[f]] < 0.0) flip(static_cast<int>(f));
    std::size_t n = 0;
    for (char x : flipped) n += x;
    return n;
}

void scale_mesh(TriangleMesh& mesh, double factor) {
    for (auto& v : mesh.vertices) v *= factor;
}

double winding_number(const TriangleMesh& mesh, const Vec3& p) {
    // Van Oosterom & Strackee solid angle of each triangle, summed, over 4*pi.
    double total = 0.0;
    for (const auto& t : mesh.faces) {
        const Vec3 a = mesh.vertices[t[0]] - p, b = mesh.vertices[t[1]] - p,
                   c = mesh.vertices[t[2]] - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * std::atan2(num, den);
    }
    return total / (4.0 * M_PI);
}

}  // namespace easyreg
