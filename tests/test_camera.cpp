// Camera models on the real HoloLens 2 AHAT unit-ray table and the pinhole fit of it.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

TEST(UnitRayTable, LoadsTheRealTable) {
    const auto& cam = test::ahat_camera();
    EXPECT_EQ(cam.kind(), "unit_ray_table");
    EXPECT_EQ(cam.width(), 512);
    EXPECT_EQ(cam.height(), 512);
    std::size_t mapped = 0;
    for (const auto& r : cam.pixel_rays())
        if (r.z() > 0) {
            ++mapped;
            EXPECT_NEAR(r.norm(), 1.0f, 1e-5f);
        }
    // The table's README: about 20 % of pixels (the corners) have no mapping.
    const double frac = static_cast<double>(mapped) / (512.0 * 512.0);
    EXPECT_GT(frac, 0.75);
    EXPECT_LT(frac, 0.85);
    // Image centre looks along +z; +u is +x, +v is +y.
    const auto c = cam.ray(256, 256).value();
    EXPECT_GT(c.z(), 0.999);
    EXPECT_GT(cam.ray(356, 256)->x(), 0.3);
    EXPECT_GT(cam.ray(256, 356)->y(), 0.3);
}

TEST(UnitRayTable, ProjectInvertsUnprojectOverTheImageCircle) {
    const auto& cam = test::ahat_camera();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uv(0.0, 511.0), depth(150.0, 1000.0);
    int tested = 0;
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
        const double u = uv(rng), v = uv(rng);
        const auto p = cam.unproject(u, v, depth(rng));
        if (!p) continue;  // outside the mapped circle
        const auto back = cam.project(*p);
        ASSERT_TRUE(back.has_value()) << "unprojected (" << u << ", " << v << ") did not project back";
        worst = std::max(worst, (back.value() - Pixel(u, v)).norm());
        ++tested;
    }
    EXPECT_GT(tested, 14000);
    EXPECT_LT(worst, 0.05) << "round-trip error over the valid image circle, px";
    // Integer pixels reproduce the table's own rays exactly.
    for (int v = 0; v < 512; v += 37)
        for (int u = 0; u < 512; u += 41) {
            if (!cam.pixel_has_ray(u, v)) continue;
            const auto r = cam.ray(u, v);
            if (!r) continue;  // a corner of the circle without all four neighbours
            EXPECT_LT((r->cast<float>() - cam.pixel_rays()[v * 512 + u]).norm(), 1e-6f);
        }
}

TEST(UnitRayTable, PointsOutsideTheFieldOfViewDoNotProject) {
    const auto& cam = test::ahat_camera();
    EXPECT_FALSE(cam.project(Vec3(0, 0, -100)).has_value());    // behind the camera
    EXPECT_FALSE(cam.project(Vec3(1000, 0, 10)).has_value());   // ~89 deg off axis
    EXPECT_FALSE(cam.unproject(0, 0, 500).has_value());          // corner: no ray
}

TEST(UnitRayTable, FieldOfViewMatchesTheDevice) {
    // Paper: 126.8 x 126.6 deg measured on their device; the table's README: -59.9..+58.6 deg
    // across the centre row of this device.
    const auto& cam = test::ahat_camera();
    double lo = 0, hi = 0;
    for (int u = 0; u < 512; ++u)
        if (auto r = cam.ray(u, 256)) {
            const double a = std::atan2(r->x(), r->z()) * 180.0 / M_PI;
            lo = std::min(lo, a);
            hi = std::max(hi, a);
        }
    EXPECT_NEAR(lo, -59.9, 0.5);
    EXPECT_NEAR(hi, 58.6, 0.5);
}

// The STTAR repository's pinhole fit of this device (shared/data/ahat/README.md). Its numbers
// are in transposed (row, column) image axes: compared with the table they agree only with
// fx<->fy, cx<->cy and p1<->p2 exchanged (1.2 deg off as printed, 0.1 deg swapped).
PinholeIntrinsics sttar_fit(bool transposed_to_our_axes) {
    PinholeIntrinsics k;
    k.width = k.height = 512;
    k.fx = 253.38;
    k.fy = 253.78;
    k.cx = 254.62;
    k.cy = 258.18;
    k.distortion = {-0.3175, 0.1237, 0.0014, -0.00016, -0.0256};
    if (transposed_to_our_axes) {
        std::swap(k.fx, k.fy);
        std::swap(k.cx, k.cy);
        std::swap(k.distortion[2], k.distortion[3]);
    }
    return k;
}

double worst_angle_to_table_deg(const CameraModel& cam, double radius_px) {
    const auto& table = test::ahat_camera();
    double worst = 0;
    for (int v = 0; v < 512; v += 3)
        for (int u = 0; u < 512; u += 3) {
            if (std::hypot(u - 256, v - 256) > radius_px) continue;
            const auto a = table.ray(u, v), b = cam.ray(u, v);
            if (!a || !b) continue;
            worst = std::max(worst, std::acos(std::min(1.0, a->dot(*b))) * 180.0 / M_PI);
        }
    return worst;
}

TEST(Pinhole, RoundTripAndAgreementWithTheTable) {
    const PinholeCamera pin(sttar_fit(true));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uv(100.0, 412.0);
    double worst_round_trip = 0.0;
    for (int k = 0; k < 3000; ++k) {
        const double u = uv(rng), v = uv(rng);
        const auto p = pin.unproject(u, v, 500.0);
        ASSERT_TRUE(p.has_value());
        worst_round_trip = std::max(worst_round_trip, (pin.project(*p).value() - Pixel(u, v)).norm());
    }
    EXPECT_LT(worst_round_trip, 1e-6);
    // The fit is of this same device: over the central field its rays agree with the table's.
    EXPECT_LT(worst_angle_to_table_deg(pin, 120), 0.2);
    EXPECT_GT(worst_angle_to_table_deg(PinholeCamera(sttar_fit(false)), 120), 1.0);
}

TEST(CameraIo, EcamAndJsonRoundTrip) {
    test::TempDir dir;
    const auto& table = test::ahat_camera();
    save_camera_ecam(dir / "ahat.ecam", table);
    const auto back = load_camera(dir / "ahat.ecam");
    ASSERT_EQ(back->kind(), "unit_ray_table");
    EXPECT_EQ(back->pixel_rays(), table.pixel_rays());

    const PinholeCamera pin(sttar_fit(true));
    save_camera_json(dir / "pin.json", pin);
    const auto pin_back = load_camera(dir / "pin.json");
    ASSERT_EQ(pin_back->kind(), "pinhole");
    EXPECT_NEAR(pin_back->project(Vec3(30, -20, 400))->x(), pin.project(Vec3(30, -20, 400))->x(), 1e-9);

    save_camera_ecam(dir / "pin.ecam", pin);
    EXPECT_EQ(load_camera(dir / "pin.ecam")->kind(), "pinhole");
}

TEST(CameraIo, DamagedFilesAreRefusedWithTheReason) {
    test::TempDir dir;
    // A .npy cut short: the message says how many bytes the table needs.
    {
        std::ifstream in(test::shared_data("ahat/ahat_lut_sttar.npy"), std::ios::binary);
        std::vector<char> bytes(4000);
        in.read(bytes.data(), bytes.size());
        std::ofstream(dir / "cut.npy", std::ios::binary).write(bytes.data(), bytes.size());
    }
    try {
        (void)load_camera(dir / "cut.npy");
        FAIL() << "a truncated table was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
    // One flipped byte in an .ecam fails its CRC.
    save_camera_ecam(dir / "a.ecam", test::ahat_camera());
    {
        std::fstream f(dir / "a.ecam", std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(100000);
        f.put('\x55');
    }
    EXPECT_THROW((void)load_camera(dir / "a.ecam"), InputError);
    std::ofstream(dir / "bad.json") << "{\"model\": \"fisheye9000\"}";
    EXPECT_THROW((void)load_camera(dir / "bad.json"), InputError);
    EXPECT_THROW((void)load_camera(dir / "missing.npy"), InputError);
}

}  // namespace
}  // namespace easyreg

#include "easyreg/io/image_io.hpp"

namespace easyreg {
namespace {

FisheyeIntrinsics ahat_like_fisheye() {
    FisheyeIntrinsics k;
    k.width = 512, k.height = 512, k.fx = 247.5, k.fy = 247.2, k.cx = 261.3, k.cy = 257.9;
    k.k = {0.02, -0.01, 0.004, -0.001};
    return k;
}

TEST(Fisheye, ProjectInvertsRayOverTheWholeImage) {
    const FisheyeCamera cam(ahat_like_fisheye());
    int checked = 0;
    for (double v = 0; v < 512; v += 7.3)
        for (double u = 0; u < 512; u += 7.3) {
            const auto r = cam.ray(u, v);
            ASSERT_TRUE(r) << u << "," << v;  // this lens sees the whole sensor (about 120 deg)
            EXPECT_NEAR(r->norm(), 1.0, 1e-12);
            const auto uv = cam.project(*r * 400.0);
            ASSERT_TRUE(uv);
            EXPECT_LT((*uv - Pixel(u, v)).norm(), 1e-6);
            ++checked;
        }
    EXPECT_GT(checked, 4000);
    // Equidistant: a ray 50 deg off the axis lands about f·θ from the principal point.
    const Vec3 off(std::sin(50 * M_PI / 180), 0, std::cos(50 * M_PI / 180));
    const auto uv = cam.project(off);
    ASSERT_TRUE(uv);
    EXPECT_NEAR(uv->x() - 261.3, 247.5 * 50 * M_PI / 180, 247.5 * 0.02);
    EXPECT_FALSE(cam.project(Vec3(0, 0, -1)).has_value());
}

TEST(Fisheye, YamlAndEcamRoundTrip) {
    test::TempDir dir;
    const FisheyeCamera cam(ahat_like_fisheye());
    save_camera_yaml(dir / "f.yaml", cam.intrinsics());
    save_camera_ecam(dir / "f.ecam", cam);
    for (const auto& file : {dir / "f.yaml", dir / "f.ecam"}) {
        const auto back = load_camera(file);
        ASSERT_EQ(back->kind(), "fisheye") << file;
        for (const auto& [u, v] : {std::pair{10.0, 20.0}, {256.0, 256.0}, {500.0, 300.0}})
            EXPECT_LT((*back->ray(u, v) - *cam.ray(u, v)).norm(), 1e-12) << file;
    }
    std::ofstream(dir / "bad.yaml") << "%YAML:1.0\n---\nimage_width: 512\nimage_height: 512\ncamera_model: fisheye\n"
                                       "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                                       "   data: [ 250., 0., 256., 0., 250., 256., 0., 0., 1. ]\n"
                                       "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
                                       "   data: [ 0., 0., 0., 0., 0. ]\n";
    try {
        (void)load_camera(dir / "bad.yaml");
        ADD_FAILURE() << "five coefficients accepted for a fisheye model";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("k1 k2 k3 k4"), std::string::npos) << e.what();
    }
}

TEST(CameraYaml, AMatrixClaimingMoreThanItHoldsIsRefusedBeforeAnyAllocation) {
    // The fuzzer's find: OpenCV sized a 48 GB matrix from a claimed `rows` before reading the
    // data; the shape must be one the node holds.
    test::TempDir dir;
    for (const char* rows : {"3000000000", "$3", "4"}) {
        std::ofstream(dir / "big.yaml") << "%YAML:1.0\n---\nimage_width: 64\nimage_height: 48\ncamera_model: pinhole\n"
                                           "camera_matrix: !!opencv-matrix\n   rows: " << rows << "\n   cols: 3\n   dt: d\n"
                                           "   data: [ 50., 0., 32., 0., 50., 24., 0., 0., 1. ]\n";
        try {
            (void)load_camera(dir / "big.yaml");
            ADD_FAILURE() << "rows " << rows << " accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("camera_matrix claims"), std::string::npos) << e.what();
        }
    }
}

}  // namespace
}  // namespace easyreg
