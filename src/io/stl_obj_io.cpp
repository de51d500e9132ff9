// STL (binary and ASCII) and Wavefront OBJ readers. STL stores every triangle's corners
// separately; they are merged here so faces share edges (orientation and components need that).
#include <cstring>
#include <map>
#include <sstream>

#include "easyreg/io/mesh_io.hpp"
#include "surface_parsers.hpp"

namespace easyreg::detail {
namespace {

class VertexMerger {
public:
    explicit VertexMerger(TriangleMesh& mesh) : mesh_(mesh) {}
    int index(const Eigen::Vector3f& p) {
        const auto key = std::array<float, 3>{p.x(), p.y(), p.z()};
        auto [it, inserted] = map_.emplace(key, static_cast<int>(mesh_.vertices.size()));
        if (inserted) mesh_.vertices.push_back(p.cast<double>());
        return it->second;
    }

private:
    TriangleMesh& mesh_;
    std::map<std::array<float, 3>, int> map_;
};

/// A corner that is NaN or infinite cannot be merged (NaN equals nothing, not even itself, and
/// breaks the map's ordering), so the file is refused as read_surface refuses such a vertex.
void check_finite(const Eigen::Vector3f& p, std::size_t triangle, const std::string& file) {
    if (!p.allFinite())
        throw InputError(file + ": triangle " + std::to_string(triangle) + " has a corner that is not finite (" +
                         std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) + ")");
}

SurfaceData finish(TriangleMesh mesh) {
    SurfaceData out;
    out.cloud.points = mesh.vertices;
    out.mesh = std::move(mesh);
    return out;
}

}  // namespace

SurfaceData parse_stl(const std::vector<std::uint8_t>& bytes, const std::string& file) {
    TriangleMesh mesh;
    VertexMerger merge(mesh);
    std::uint32_t count = 0;
    if (bytes.size() >= 84) std::memcpy(&count, bytes.data() + 80, 4);
    const bool binary = bytes.size() >= 84 && bytes.size() == 84 + 50ull * count;
    const bool says_solid = bytes.size() >= 5 && std::memcmp(bytes.data(), "solid", 5) == 0;
    if (binary) {
        mesh.faces.reserve(count);
        for (std::uint32_t f = 0; f < count; ++f) {
            const std::uint8_t* rec = bytes.data() + 84 + 50ull * f;
            Eigen::Vector3i tri;
            for (int k = 0; k < 3; ++k) {
                Eigen::Vector3f p;
                std::memcpy(p.data(), rec + 12 + 12 * k, 12);
                check_finite(p, f, file);
                tri[k] = merge.index(p);
            }
            mesh.faces.push_back(tri);
        }
        return finish(std::move(mesh));
    }
    if (!says_solid) {
        if (bytes.size() >= 84)
            throw InputError(file + ": binary STL declares " + std::to_string(count) +
                             " triangles (" + std::to_string(84 + 50ull * count) +
                             " bytes) but the file has " + std::to_string(bytes.size()) +
                             " bytes: truncated or not an STL file");
        throw InputError(file + ": too short to be an STL file");
    }
    std::istringstream in(std::string(bytes.begin(), bytes.end()));
    std::string tok;
    std::vector<int> corners;
    std::size_t line_facets = 0;
    while (in >> tok) {
        if (tok == "vertex") {
            Eigen::Vector3f p;
            if (!(in >> p.x() >> p.y() >> p.z()))
                throw InputError(file + ": malformed vertex in ASCII STL facet " + std::to_string(line_facets));
            check_finite(p, line_facets, file);
            corners.push_back(merge.index(p));
        } else if (tok == "endfacet") {
            if (corners.size() != 3)
                throw InputError(file + ": ASCII STL facet " + std::to_string(line_facets) + " has " +
                                 std::to_string(corners.size()) + " vertices, expected 3");
            mesh.faces.emplace_back(corners[0], corners[1], corners[2]);
            corners.clear();
            ++line_facets;
        }
    }
    if (!corners.empty()) throw InputError(file + ": ASCII STL ends inside a facet (truncated)");
    if (mesh.faces.empty()) throw InputError(file + ": STL file has no triangles");
    return finish(std::move(mesh));
}

SurfaceData parse_obj(const std::vector<std::uint8_t>& bytes, const std::string& file) {
    TriangleMesh mesh;
    std::istringstream in(std::string(bytes.begin(), bytes.end()));
    std::string line;
    std::size_t line_no = 0;
    std::vector<int> poly;
    while (std::getline(in, line)) {
        ++line_no;
        std::istringstream ls(line);
        std::string kw;
        ls >> kw;
        if (kw == "v") {
            Vec3 p;
            if (!(ls >> p.x() >> p.y() >> p.z()))
                throw InputError(file + ":" + std::to_string(line_no) + ": malformed vertex");
            mesh.vertices.push_back(p);
        } else if (kw == "f") {
            poly.clear();
            std::string ref;
            while (ls >> ref) {
                int idx = 0;
                try {
                    idx = std::stoi(ref.substr(0, ref.find('/')));
                } catch (const std::exception&) {
                    throw InputError(file + ":" + std::to_string(line_no) + ": malformed face index '" + ref + "'");
                }
                // OBJ indices are 1-based; negative ones count back from the latest vertex.
                idx = idx < 0 ? static_cast<int>(mesh.vertices.size()) + idx : idx - 1;
                poly.push_back(idx);
            }
            if (poly.size() < 3)
                throw InputError(file + ":" + std::to_string(line_no) + ": face with fewer than 3 vertices");
            for (std::size_t k = 2; k < poly.size(); ++k)
                mesh.faces.emplace_back(poly[0], poly[k - 1], poly[k]);
        }
    }
    return finish(std::move(mesh));
}

}  // namespace easyreg::detail
