// Normals, curvature, keypoints and visibility (FPFH: fpfh.cpp). PCL types stay in this file.
#include "easyreg/registration/features.hpp"

#include "pcl_convert.hpp"

#include <pcl/features/normal_3d_omp.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

namespace easyreg {
namespace {

std::int64_t voxel_key(const Vec3& p, double voxel) {
    const auto q = (p / voxel).array().floor().cast<std::int64_t>();
    return (q.x() & 0x1fffff) | ((q.y() & 0x1fffff) << 21) | ((q.z() & 0x1fffff) << 42);
}

}  // namespace

PointCloud voxel_downsample(const PointCloud& cloud, double voxel_mm) {
    struct Acc {
        Vec3 p = Vec3::Zero(), n = Vec3::Zero();
        int count = 0;
    };
    std::unordered_map<std::int64_t, std::size_t> slot;
    std::vector<Acc> acc;
    slot.reserve(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        auto [it, fresh] = slot.emplace(voxel_key(cloud.points[i], voxel_mm), acc.size());
        if (fresh) acc.emplace_back();
        Acc& a = acc[it->second];
        a.p += cloud.points[i];
        if (cloud.has_normals()) a.n += cloud.normals[i];
        ++a.count;
    }
    PointCloud out;
    out.points.reserve(acc.size());
    for (const auto& a : acc) {
        out.points.push_back(a.p / a.count);
        if (cloud.has_normals()) out.normals.push_back(a.n.norm() > 0 ? Vec3(a.n.normalized()) : Vec3::UnitZ());
    }
    return out;
}

void estimate_normals_and_curvature(PointCloud& cloud, std::vector<double>& curvature,
                                    double radius_mm, const std::optional<Vec3>& viewpoint) {
    const auto pc = detail::to_pcl_normals(cloud);
    pcl::NormalEstimationOMP<pcl::PointNormal, pcl::Normal> ne;
    ne.setNumberOfThreads(0);
    ne.setInputCloud(pc);
    ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
    ne.setRadiusSearch(radius_mm);
    if (viewpoint) ne.setViewPoint(static_cast<float>(viewpoint->x()), static_cast<float>(viewpoint->y()),
                                   static_cast<float>(viewpoint->z()));
    pcl::PointCloud<pcl::Normal> normals;
    ne.compute(normals);
    // Model and scene get the same estimator, so their descriptors are comparable; a model's
    // given (outward mesh) normals only decide the sign.
    const bool signed_by_given = !viewpoint && cloud.has_normals();
    const std::vector<Vec3> given = signed_by_given ? cloud.normals : std::vector<Vec3>{};
    curvature.assign(cloud.size(), 0.0);
    if (!signed_by_given) cloud.normals.assign(cloud.size(), Vec3::UnitZ());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const auto& n = normals[i];
        if (!std::isfinite(n.normal_x)) continue;  // too few neighbours: keep what we had
        curvature[i] = n.curvature;
        Vec3 v = Vec3(n.normal_x, n.normal_y, n.normal_z).normalized();
        if (signed_by_given && v.dot(given[i]) < 0) v = -v;
        cloud.normals[i] = v;
    }
}

std::vector<int> sample_keypoints(const PointCloud& cloud, const std::vector<double>& curvature,
                                  const FeatureParams& p) {
    // Weighted sampling without replacement (Efraimidis-Spirakis keys u^(1/w)), then greedy
    // acceptance in key order with a minimum spacing kept by a voxel hash of accepted points.
    if (p.keypoint_spacing_mm <= 0.0 && p.max_keypoints >= static_cast<int>(cloud.size())) {
        std::vector<int> all(cloud.size());
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
        return all;
    }
    std::mt19937_64 rng(p.seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::vector<std::pair<double, int>> keys;
    keys.reserve(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const double w = p.sampling == KeypointSampling::curvature ? std::max(curvature[i], 1e-9) : 1.0;
        keys.emplace_back(std::log(std::max(uni(rng), 1e-300)) / w, static_cast<int>(i));
    }
    std::sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    const double cell = std::max(p.keypoint_spacing_mm, 1e-3);
    std::unordered_map<std::int64_t, std::vector<int>> grid;
    std::vector<int> chosen;
    const double s2 = cell * cell;
    for (const auto& [key, i] : keys) {
        if (static_cast<int>(chosen.size()) >= p.max_keypoints) break;
        const Vec3& q = cloud.points[i];
        bool free = true;
        for (int dx = -1; dx <= 1 && free; ++dx)
            for (int dy = -1; dy <= 1 && free; ++dy)
                for (int dz = -1; dz <= 1 && free; ++dz) {
                    auto it = grid.find(voxel_key(q + cell * Vec3(dx, dy, dz), cell));
                    if (it == grid.end()) continue;
                    for (int j : it->second)
                        if ((cloud.points[j] - q).squaredNorm() < s2) {
                            free = false;
                            break;
                        }
                }
        if (!free) continue;
        grid[voxel_key(q, cell)].push_back(i);
        chosen.push_back(i);
    }
    return chosen;
}

std::vector<int> visible_from(const PointCloud& cloud, const Vec3& view_dir, double cell_mm,
                              double depth_tolerance_mm) {
    const Vec3 v = view_dir.normalized();
    const Vec3 a = v.unitOrthogonal(), b = v.cross(a);
    std::unordered_map<std::int64_t, double> nearest;  // cell -> smallest depth along v
    auto cell_of = [&](const Vec3& p) {
        const auto i = static_cast<std::int64_t>(std::floor(p.dot(a) / cell_mm));
        const auto j = static_cast<std::int64_t>(std::floor(p.dot(b) / cell_mm));
        return (i & 0xffffffff) | (j << 32);
    };
    for (const auto& p : cloud.points) {
        auto [it, fresh] = nearest.emplace(cell_of(p), p.dot(v));
        if (!fresh) it->second = std::min(it->second, p.dot(v));
    }
    std::vector<int> out;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Vec3& p = cloud.points[i];
        if (cloud.has_normals() && cloud.normals[i].dot(v) >= 0) continue;  // faces away
        if (p.dot(v) <= nearest.at(cell_of(p)) + depth_tolerance_mm) out.push_back(static_cast<int>(i));
    }
    return out;
}

std::vector<Vec3> sphere_directions(int count) {
    std::vector<Vec3> dirs;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < count; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / count;
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return dirs;
}

}  // namespace easyreg
