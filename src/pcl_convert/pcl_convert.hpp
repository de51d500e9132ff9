#pragma once
// Conversions from our Eigen types to PCL's, for the .cpp files that call PCL. Internal: PCL
// types never reach include/easyreg/.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <vector>

#include "easyreg/registration/features.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg::detail {

inline pcl::PointXYZ to_pcl_point(const Vec3& p) {
    return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

inline pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl_xyz(const std::vector<Vec3>& pts) {
    auto out = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    out->reserve(pts.size());
    for (const auto& p : pts) out->push_back(to_pcl_point(p));
    return out;
}

/// Points with normals (zero normals where the cloud has none).
inline pcl::PointCloud<pcl::PointNormal>::Ptr to_pcl_normals(const PointCloud& c) {
    auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
    out->resize(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
        auto& p = (*out)[i];
        p.x = static_cast<float>(c.points[i].x());
        p.y = static_cast<float>(c.points[i].y());
        p.z = static_cast<float>(c.points[i].z());
        const Vec3 n = c.has_normals() ? c.normals[i] : Vec3::Zero();
        p.normal_x = static_cast<float>(n.x());
        p.normal_y = static_cast<float>(n.y());
        p.normal_z = static_cast<float>(n.z());
    }
    return out;
}

inline pcl::PointCloud<pcl::FPFHSignature33>::Ptr to_pcl_fpfh(const std::vector<Fpfh>& d) {
    auto out = std::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
    out->resize(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) std::copy(d[i].begin(), d[i].end(), (*out)[i].histogram);
    return out;
}

}  // namespace easyreg::detail
