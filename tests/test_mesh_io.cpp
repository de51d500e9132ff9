// Mesh and point-cloud readers: every format on real data, and clear errors on bad files.
#include <gtest/gtest.h>

#include <fstream>

#include "easyreg/io/mesh_io.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

std::string what_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

void write_binary_stl(const std::filesystem::path& p, const TriangleMesh& m) {
    std::ofstream out(p, std::ios::binary);
    char header[80] = "binary stl written by a test";
    out.write(header, 80);
    const auto n = static_cast<std::uint32_t>(m.faces.size());
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& f : m.faces) {
        const float normal[3] = {0, 0, 0};
        out.write(reinterpret_cast<const char*>(normal), 12);
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3f v = m.vertices[f[k]].cast<float>();
            out.write(reinterpret_cast<const char*>(v.data()), 12);
        }
        const std::uint16_t attr = 0;
        out.write(reinterpret_cast<const char*>(&attr), 2);
    }
}

TEST(MeshIo, ReadsTheSharedCtMesh) {
    const auto m = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    EXPECT_EQ(m.vertices.size(), 4631u);  // SOURCES.md
    EXPECT_EQ(m.faces.size(), 9262u);
    const Vec3 size = bounding_box(m.vertices).size();
    EXPECT_NEAR(size.x(), 92.3, 0.1);
    EXPECT_NEAR(size.y(), 94.6, 0.1);
    EXPECT_NEAR(size.z(), 54.6, 0.1);
}

TEST(MeshIo, StlBinaryAsciiObjAndAsciiPlyAgree) {
    test::TempDir dir;
    const auto m = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    write_binary_stl(dir / "v.stl", m);
    {
        std::ofstream a(dir / "a.stl");
        a << "solid test\n";
        for (const auto& f : m.faces) {
            a << " facet normal 0 0 0\n  outer loop\n";
            for (int k = 0; k < 3; ++k) {
                const Eigen::Vector3f v = m.vertices[f[k]].cast<float>();
                a << std::setprecision(9) << "   vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
            }
            a << "  endloop\n endfacet\n";
        }
        a << "endsolid test\n";
        std::ofstream o(dir / "v.obj");
        o << std::setprecision(17) << "# test\n";
        for (const auto& v : m.vertices) o << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
        for (const auto& f : m.faces) o << "f " << f[0] + 1 << "/1 " << f[1] + 1 << " " << f[2] + 1 << "\n";
        std::ofstream p(dir / "v.ply");
        p << std::setprecision(17) << "ply\nformat ascii 1.0\ncomment test\nelement vertex "
          << m.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n"
          << "property uchar red\nelement face " << m.faces.size()
          << "\nproperty list uchar int vertex_indices\nend_header\n";
        for (const auto& v : m.vertices) p << v.x() << " " << v.y() << " " << v.z() << " 7\n";
        for (const auto& f : m.faces) p << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
    }
    const double area = surface_area(m);
    for (const char* name : {"v.stl", "a.stl", "v.obj", "v.ply"}) {
        const auto r = read_mesh(dir / name);
        EXPECT_EQ(r.faces.size(), m.faces.size()) << name;
        // STL stores corners per triangle; the reader merges them back to shared vertices.
        EXPECT_EQ(r.vertices.size(), m.vertices.size()) << name;
        EXPECT_NEAR(surface_area(r), area, 1e-3 * area) << name;
    }
}

TEST(MeshIo, TruncatedAndMalformedFilesNameTheFault) {
    test::TempDir dir;
    const auto src = test::shared_data("vertebra_L3_vhm.ply");
    std::filesystem::copy_file(src, dir / "cut.ply");
    std::filesystem::resize_file(dir / "cut.ply", std::filesystem::file_size(src) / 2);
    const std::string cut = what_of([&] { (void)read_mesh(dir / "cut.ply"); });
    EXPECT_NE(cut.find("truncated"), std::string::npos) << cut;
    EXPECT_NE(cut.find("cut.ply"), std::string::npos) << cut;

    write_binary_stl(dir / "t.stl", test::square_mesh(10));
    std::filesystem::resize_file(dir / "t.stl", std::filesystem::file_size(dir / "t.stl") - 10);
    EXPECT_NE(what_of([&] { (void)read_mesh(dir / "t.stl"); }).find("truncated"), std::string::npos);

    std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    EXPECT_NE(what_of([&] { (void)read_mesh(dir / "bad.obj"); }).find("vertex"), std::string::npos);

    std::ofstream(dir / "x.off") << "OFF\n";
    EXPECT_NE(what_of([&] { (void)read_surface(dir / "x.off"); }).find("unsupported"), std::string::npos);
    EXPECT_NE(what_of([&] { (void)read_surface(dir / "none.ply"); }).find("no such file"), std::string::npos);
    std::ofstream(dir / "empty.stl");
    EXPECT_FALSE(what_of([&] { (void)read_surface(dir / "empty.stl"); }).empty());
}

TEST(MeshIo, PointCloudPlyAndPcdRoundTrip) {
    test::TempDir dir;
    PointCloud c;
    for (int i = 0; i < 100; ++i) {
        c.points.emplace_back(i, 2.0 * i, -0.5 * i);
        c.normals.push_back(Vec3(1, i, 0).normalized());
    }
    write_point_cloud_ply(dir / "c.ply", c, "test");
    const auto back = read_point_cloud_ply(dir / "c.ply");
    ASSERT_EQ(back.size(), 100u);
    ASSERT_TRUE(back.has_normals());
    EXPECT_NEAR((back.points[42] - c.points[42]).norm(), 0.0, 1e-4);
    EXPECT_NEAR((back.normals[42] - c.normals[42]).norm(), 0.0, 1e-6);
    EXPECT_FALSE(std::filesystem::exists(dir / "c.ply.tmp"));

    std::ofstream(dir / "c.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\n"
                                    "SIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH 2\n"
                                    "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
                                    "1 2 3 0 0 1\n4 5 6 1 0 0\n";
    const auto pcd = read_surface(dir / "c.pcd");
    EXPECT_FALSE(pcd.is_mesh());
    ASSERT_EQ(pcd.cloud.size(), 2u);
    EXPECT_TRUE(pcd.cloud.has_normals());
    EXPECT_DOUBLE_EQ(pcd.cloud.points[1].y(), 5.0);
}

}  // namespace
}  // namespace easyreg
