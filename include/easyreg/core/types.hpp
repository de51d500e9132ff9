#pragma once
// Basic geometric types shared by every module. Units are millimetres unless a name says
// otherwise; poses are named T_<to>_<from> (T_camera_model maps model points into the camera).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace easyreg {

using Vec3 = Eigen::Vector3d;
using Pose = Eigen::Isometry3d;

/// A point cloud in one named frame, in mm. `normals` is either empty or the same size as
/// `points` (unit length). Plain vectors so callers can build them without any library.
struct PointCloud {
    std::vector<Vec3> points;
    std::vector<Vec3> normals;

    [[nodiscard]] std::size_t size() const { return points.size(); }
    [[nodiscard]] bool empty() const { return points.empty(); }
    [[nodiscard]] bool has_normals() const {
        return !normals.empty() && normals.size() == points.size();
    }
};

/// Axis-aligned bounding box in mm.
struct Aabb {
    Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

    void extend(const Vec3& p) {
        min = min.cwiseMin(p);
        max = max.cwiseMax(p);
    }
    [[nodiscard]] bool valid() const { return (max.array() >= min.array()).all(); }
    [[nodiscard]] Vec3 size() const { return valid() ? Vec3(max - min) : Vec3::Zero(); }
    [[nodiscard]] Vec3 center() const { return 0.5 * (min + max); }
};

[[nodiscard]] Aabb bounding_box(const std::vector<Vec3>& points);

/// Applies T_to_from to every point (and rotates normals).
[[nodiscard]] PointCloud transformed(const PointCloud& cloud, const Pose& T_to_from);

/// Rotation angle of R in degrees, in [0, 180].
[[nodiscard]] double rotation_angle_deg(const Eigen::Matrix3d& R);

/// How far one pose of the model is from another: the rotation between them and the distance
/// the model point `centre_model` (model frame, mm) moves, so the translation error does not
/// depend on where the model's origin happens to be.
struct PoseError {
    double translation_mm = 0.0;
    double rotation_deg = 0.0;
};
[[nodiscard]] PoseError pose_error(const Pose& T_a_model, const Pose& T_b_model, const Vec3& centre_model);

}  // namespace easyreg
