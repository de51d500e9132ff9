// PCD point clouds through PCL; PCL types stay in this file.
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "easyreg/io/mesh_io.hpp"
#include "surface_parsers.hpp"

namespace easyreg::detail {

SurfaceData read_pcd(const std::string& file) {
    pcl::PCLPointCloud2 blob;
    pcl::PCDReader reader;
    if (reader.read(file, blob) < 0) throw InputError(file + ": not a readable PCD file");
    auto has = [&](const char* name) {
        for (const auto& f : blob.fields)
            if (f.name == name) return true;
        return false;
    };
    SurfaceData out;
    if (has("normal_x")) {
        pcl::PointCloud<pcl::PointNormal> c;
        pcl::fromPCLPointCloud2(blob, c);
        for (const auto& p : c) {
            out.cloud.points.emplace_back(p.x, p.y, p.z);
            out.cloud.normals.emplace_back(p.normal_x, p.normal_y, p.normal_z);
        }
    } else {
        pcl::PointCloud<pcl::PointXYZ> c;
        pcl::fromPCLPointCloud2(blob, c);
        for (const auto& p : c) out.cloud.points.emplace_back(p.x, p.y, p.z);
    }
    return out;
}

}  // namespace easyreg::detail
