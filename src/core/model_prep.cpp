#include "easyreg/core/model_prep.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace easyreg {

double to_mm_factor(LengthUnit unit) { return unit == LengthUnit::metre ? 1000.0 : 1.0; }
const char* unit_name(LengthUnit unit) { return unit == LengthUnit::metre ? "m" : "mm"; }

std::optional<std::string> implausible_units_message(const Aabb& box, LengthUnit unit,
                                                     const UnitCheck& check) {
    if (!box.valid()) return "the surface has no points";
    const double extent = box.size().maxCoeff();
    const double extent_mm = extent * to_mm_factor(unit);
    if (extent_mm >= check.min_plausible_extent_mm && extent_mm <= check.max_plausible_extent_mm)
        return std::nullopt;
    std::ostringstream msg;
    msg << "the surface is " << extent << " " << unit_name(unit) << " across (" << extent_mm
        << " mm), which is not a plausible anatomy size (" << check.min_plausible_extent_mm
        << " to " << check.max_plausible_extent_mm << " mm)";
    if (unit == LengthUnit::millimetre && extent * 1000.0 >= check.min_plausible_extent_mm &&
        extent * 1000.0 <= check.max_plausible_extent_mm)
        msg << "; it looks like metres: pass --units m";
    else if (unit == LengthUnit::metre && extent >= check.min_plausible_extent_mm &&
             extent <= check.max_plausible_extent_mm)
        msg << "; it looks like millimetres: pass --units mm";
    else
        msg << "; check the units the mesh was exported in";
    return msg.str();
}

namespace {

void check_params(const SamplingParams& p) {
    if (p.points < 1) throw std::invalid_argument("--points must be at least 1");
    if (p.oversample < 1) throw std::invalid_argument("oversample must be at least 1");
}

PreparedModel thin(const PointCloud& candidates, std::size_t count, const SamplingProgress& progress) {
    PreparedModel out;
    const auto idx = farthest_point_sample(candidates.points, count, 0, &out.spacing_mm, progress);
    out.cloud.points.reserve(idx.size());
    out.cloud.normals.reserve(idx.size());
    for (auto i : idx) {
        out.cloud.points.push_back(candidates.points[i]);
        out.cloud.normals.push_back(candidates.normals[i]);
    }
    return out;
}

}  // namespace

PreparedModel prepare_model_from_mesh(TriangleMesh mesh, const SamplingParams& params) {
    check_params(params);
    validate_mesh(mesh);
    const std::size_t flipped = orient_outward(mesh);

    std::vector<double> cdf(mesh.faces.size());
    double area = 0.0;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        area += 0.5 * mesh.face_normal_unnormalized(f).norm();
        cdf[f] = area;
    }
    if (!(area > 0.0)) throw std::invalid_argument("the mesh has no surface area (no faces, or all degenerate)");

    const std::size_t n_candidates = static_cast<std::size_t>(params.points) * params.oversample;
    std::mt19937_64 rng(params.seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    PointCloud candidates;
    candidates.points.reserve(n_candidates);
    candidates.normals.reserve(n_candidates);
    for (std::size_t k = 0; k < n_candidates; ++k) {
        const double r = uni(rng) * area;
        const std::size_t f = std::min<std::size_t>(
            std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin(), cdf.size() - 1);
        const auto& t = mesh.faces[f];
        // Uniform over the triangle: the square-root trick (Osada et al. 2002).
        const double s = std::sqrt(uni(rng)), b = uni(rng);
        const Vec3 p = (1 - s) * mesh.vertices[t[0]] + s * (1 - b) * mesh.vertices[t[1]] +
                       s * b * mesh.vertices[t[2]];
        candidates.points.push_back(p);
        candidates.normals.push_back(mesh.face_normal_unnormalized(f).normalized());
    }
    PreparedModel out = thin(candidates, static_cast<std::size_t>(params.points), params.progress);
    out.surface_area_mm2 = area;
    out.faces_flipped = flipped;
    return out;
}

PreparedModel prepare_model_from_cloud(const PointCloud& cloud, const SamplingParams& params) {
    check_params(params);
    if (cloud.empty()) throw std::invalid_argument("the point cloud is empty");
    if (!cloud.has_normals())
        throw std::invalid_argument(
            "the point cloud has no normals; give a mesh (STL/PLY/OBJ) so outward normals can be "
            "computed from its faces");
    return thin(cloud, static_cast<std::size_t>(params.points), params.progress);
}

}  // namespace easyreg
