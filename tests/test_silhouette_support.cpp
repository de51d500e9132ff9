// The gate's inlier share: of the scene points inside the model's silhouette, those on its
// surface. A sphere 500 mm in front of the camera with a background plane behind it, sampled
// along rays 1 mm apart at the sphere, the way a depth camera sees it. What it buys on the
// served path (the tibia from 800 mm registers) is held by tests/test_every_anatomy.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "easyreg/registration/icp.hpp"
#include "easyreg/registration/silhouette_support.hpp"

namespace easyreg {
namespace {

constexpr double kRadius = 40.0, kDepth = 500.0, kPlane = 560.0;  // mm, camera frame

PointCloud sphere_model(int n) {  // model frame: centred on the origin, outward normals
    PointCloud c;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z);
        const Vec3 u(r * std::cos(golden * i), r * std::sin(golden * i), z);
        c.points.push_back(kRadius * u);
        c.normals.push_back(u);
    }
    return c;
}

/// Range along the ray `d` (unit, camera frame) to the sphere at `centre`; nullopt if it misses.
std::optional<double> sphere_range(const Vec3& d, const Vec3& centre) {
    const double b = d.dot(centre), disc = b * b - (centre.squaredNorm() - kRadius * kRadius);
    if (disc < 0) return std::nullopt;
    return b - std::sqrt(disc);
}

/// What the camera sees over a 200 mm square at the sphere's depth: the sphere, else the plane
/// behind it; `front` (optional) a surface at that depth covering x < 0 in front of both.
PointCloud scene_of_sphere(const Vec3& centre, std::optional<double> front = std::nullopt) {
    PointCloud s;
    for (double x = -100; x <= 100; x += 1.0)
        for (double y = -100; y <= 100; y += 1.0) {
            const Vec3 d = Vec3(x, y, kDepth).normalized();
            if (front && x < 0) {
                s.points.push_back(d * (*front / d.z()));
                continue;
            }
            const auto r = sphere_range(d, centre);
            s.points.push_back(r ? Vec3(d * *r) : Vec3(d * (kPlane / d.z())));
        }
    return s;
}

struct Sphere {
    PointCloud model = sphere_model(3000);  // ~2.6 mm spacing
    IcpTarget target{model};
    Aabb box = bounding_box(model.points);
    Pose T_camera_model = Pose(Eigen::Translation3d(0, 0, kDepth));
};

TEST(SilhouetteSupport, TheRightPoseIsExplainedAndTheBackgroundBesideItSaysNothing) {
    const Sphere s;
    const PointCloud scene = scene_of_sphere(s.T_camera_model.translation());
    const SilhouetteSupport r = silhouette_support(s.target, s.box, scene, s.T_camera_model);
    // The silhouette is a disc of ~80 mm: ~5000 of the 40401 points; the plane beside it is left out.
    EXPECT_GT(r.covered, 4000);
    EXPECT_LT(r.covered, 6500);
    EXPECT_GT(r.fraction(), 0.9);
}

TEST(SilhouetteSupport, APoseSlidOffTheAnatomySeesThroughItself) {
    const Sphere s;
    const PointCloud scene = scene_of_sphere(s.T_camera_model.translation());
    // Half a radius aside: half the silhouette now covers the plane behind, seen through it.
    const Pose slid = Pose(Eigen::Translation3d(20, 0, 0)) * s.T_camera_model;
    const SilhouetteSupport r = silhouette_support(s.target, s.box, scene, slid);
    EXPECT_LT(r.fraction(), 0.5);
    EXPECT_GT(r.covered, 4000);  // the seen-through plane counts against the pose
}

TEST(SilhouetteSupport, AnOccluderInFrontOfTheBoxIsNotCountedButOneInsideIt) {
    const Sphere s;
    // A hand 100 mm in front of the sphere hides its left half: what is left still fits.
    const SilhouetteSupport held = silhouette_support(s.target, s.box, scene_of_sphere(s.T_camera_model.translation(), 400.0),
                                                      s.T_camera_model);
    EXPECT_GT(held.fraction(), 0.9);
    EXPECT_LT(held.covered, 3500);  // only the right half's points count
    // A hand lying on it (2 mm above its top, inside the model box) lands on no model.
    const SilhouetteSupport lying = silhouette_support(s.target, s.box, scene_of_sphere(s.T_camera_model.translation(), 458.0),
                                                       s.T_camera_model);
    EXPECT_LT(lying.fraction(), 0.6);
    EXPECT_GT(lying.covered, 4000);
}

TEST(SilhouetteSupport, NoModelInViewCoversNothing) {
    const Sphere s;
    const PointCloud scene = scene_of_sphere(s.T_camera_model.translation());
    const Pose behind_the_camera = Pose(Eigen::Translation3d(0, 0, -2 * kDepth)) * s.T_camera_model;
    const SilhouetteSupport r = silhouette_support(s.target, s.box, scene, behind_the_camera);
    EXPECT_EQ(r.covered, 0);
    EXPECT_EQ(r.fraction(), 0.0);
}

}  // namespace
}  // namespace easyreg
