// Model preparation on real CT/MRI-derived meshes: count, even spread, outward normals,
// preserved extent, and units refusal.
#include <gtest/gtest.h>

#include <random>

#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

double min_neighbour_distance(const std::vector<Vec3>& pts) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < pts.size(); ++i)
        for (std::size_t j = i + 1; j < pts.size(); ++j) best = std::min(best, (pts[i] - pts[j]).squaredNorm());
    return std::sqrt(best);
}

// Fraction of sampled model points whose normal points out of the closed mesh: a step along
// the normal leaves the solid (winding number ~0), a step against it enters (~1).
double outward_fraction(const TriangleMesh& mesh, const PointCloud& cloud, double step_mm) {
    int ok = 0, n = 0;
    for (std::size_t i = 0; i < cloud.size(); i += 25, ++n) {
        const double out = winding_number(mesh, cloud.points[i] + step_mm * cloud.normals[i]);
        const double in = winding_number(mesh, cloud.points[i] - step_mm * cloud.normals[i]);
        ok += out < 0.5 && in > 0.5;
    }
    return static_cast<double>(ok) / n;
}

class PrepareSharedMesh : public ::testing::TestWithParam<const char*> {};

TEST_P(PrepareSharedMesh, EvenOutwardAndTrueToSize) {
    const TriangleMesh mesh = read_mesh(test::shared_data(GetParam()));
    const PreparedModel model = prepare_model_from_mesh(mesh, SamplingParams{});
    ASSERT_EQ(model.cloud.size(), 5000u);
    ASSERT_TRUE(model.cloud.has_normals());
    for (const auto& n : model.cloud.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-9);

    // Outward normals (closed meshes, judged by winding number).
    EXPECT_GT(outward_fraction(mesh, model.cloud, 0.3), 0.97) << GetParam();

    // Bounding box preserved: inside the mesh's, and within a couple of spacings of it.
    const Aabb mb = bounding_box(mesh.vertices), pb = bounding_box(model.cloud.points);
    for (int a = 0; a < 3; ++a) {
        EXPECT_GE(pb.min[a], mb.min[a] - 1e-6);
        EXPECT_LE(pb.max[a], mb.max[a] + 1e-6);
        EXPECT_NEAR(pb.size()[a], mb.size()[a], 2.0 * model.spacing_mm) << GetParam() << " axis " << a;
    }
    // Even spread: no two points closer than the thinning radius; every surface point close.
    EXPECT_GE(min_neighbour_distance(model.cloud.points), model.spacing_mm - 1e-9);
    SamplingParams dense;
    dense.points = 2000;
    dense.oversample = 1;  // plain area-weighted random surface points
    dense.seed = 99;
    const auto probe = prepare_model_from_mesh(mesh, dense).cloud.points;
    double worst = 0;
    for (const auto& q : probe) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& p : model.cloud.points) best = std::min(best, (p - q).squaredNorm());
        worst = std::max(worst, std::sqrt(best));
    }
    EXPECT_LT(worst, 1.6 * model.spacing_mm) << "coverage radius vs spacing " << model.spacing_mm;
    // A spacing that fits the surface area: 5000 disks of radius ~spacing/2 cover about it.
    EXPECT_NEAR(model.spacing_mm, std::sqrt(model.surface_area_mm2 / 5000.0), 0.5 * model.spacing_mm);
}

INSTANTIATE_TEST_SUITE_P(SharedData, PrepareSharedMesh,
                         ::testing::Values("vertebra_L3_vhm.ply", "tibia_left_vhf.ply",
                                           "spine_lumbar_L1-L5_ct3mm.ply"));

TEST(PrepareModel, RepairsInconsistentWinding) {
    TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    const TriangleMesh original = mesh;
    std::mt19937 rng(5);
    for (auto& f : mesh.faces)
        if (rng() % 3 == 0) std::swap(f[1], f[2]);  // a third of the faces inside out
    for (auto& f : mesh.faces) std::swap(f[1], f[2]);  // and then the whole mesh inverted
    const PreparedModel model = prepare_model_from_mesh(mesh, SamplingParams{});
    EXPECT_GT(model.faces_flipped, 0u);
    EXPECT_GT(outward_fraction(original, model.cloud, 0.3), 0.97);
}

TEST(PrepareModel, DeterministicForASeed) {
    const TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    SamplingParams p;
    p.points = 1000;
    const auto a = prepare_model_from_mesh(mesh, p), b = prepare_model_from_mesh(mesh, p);
    EXPECT_EQ(a.cloud.points, b.cloud.points);
    p.seed = 2;
    EXPECT_NE(prepare_model_from_mesh(mesh, p).cloud.points, a.cloud.points);
}

TEST(UnitsCheck, RefusesImplausibleSizesAndSuggestsTheUnit) {
    // The Stanford bunny is stored in metres (0.156 across): read as mm it is 0.16 mm.
    const auto bunny = read_mesh(test::shared_data("bunny.ply"));
    const Aabb box = bounding_box(bunny.vertices);
    const auto as_mm = implausible_units_message(box, LengthUnit::millimetre);
    ASSERT_TRUE(as_mm.has_value());
    EXPECT_NE(as_mm->find("--units m"), std::string::npos) << *as_mm;
    EXPECT_FALSE(implausible_units_message(box, LengthUnit::metre).has_value());

    // A spine in mm labelled metres would be 200 m long.
    const auto spine = read_mesh(test::shared_data("spine_lumbar_L1-L5_vhm.ply"));
    const auto as_m = implausible_units_message(bounding_box(spine.vertices), LengthUnit::metre);
    ASSERT_TRUE(as_m.has_value());
    EXPECT_NE(as_m->find("--units mm"), std::string::npos) << *as_m;
    EXPECT_FALSE(implausible_units_message(bounding_box(spine.vertices), LengthUnit::millimetre));
}

TEST(PrepareModel, PointCloudInputNeedsNormals) {
    PointCloud c;
    c.points = {{0, 0, 0}, {1, 0, 0}};
    EXPECT_THROW((void)prepare_model_from_cloud(c), std::invalid_argument);
    c.normals = {{0, 0, 1}, {0, 0, 1}};
    SamplingParams p;
    p.points = 5000;
    EXPECT_EQ(prepare_model_from_cloud(c, p).cloud.size(), 2u);  // cannot invent points
}

}  // namespace
}  // namespace easyreg
