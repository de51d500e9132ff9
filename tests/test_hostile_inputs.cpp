// Files crafted to hurt the readers (an adversarial review found each): deep JSON, invalid
// UTF-8, sizes claimed far beyond the bytes there, NaN vertices. Each is a real file in a temp
// dir; each must be refused with an InputError naming the file (exit 3), quickly, or read.
#include <gtest/gtest.h>

#include <set>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/byte_io.hpp"
#include "easyreg/io/camera_io.hpp"
#include "easyreg/io/hl2ss_files.hpp"
#include "easyreg/io/json_text.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/io/recording.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

using Run = test::CliRun;
Run run(const std::string& args) { return test::run_cli(args); }
std::string q(const std::filesystem::path& p) { return test::quoted(p); }

std::string input_error(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no InputError)";
}

void write_bytes(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::string nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

const std::string kLatin1Name = "Wirbels\xe4ule.ply";  // "Wirbelsäule" in Latin-1: not UTF-8

PinholeCamera small_camera() {
    PinholeIntrinsics k;
    k.width = 8;
    k.height = 6;
    k.fx = k.fy = 10;
    k.cx = 4;
    k.cy = 3;
    return PinholeCamera(k);
}

/// An .ereg header as the writer lays it out, with any camera block and metadata bytes.
std::vector<std::uint8_t> ereg_header(const std::vector<std::uint8_t>& camera_block, std::uint32_t claimed_meta_len,
                                      const std::string& meta) {
    detail::ByteWriter w;
    w.put_bytes("EREG", 4);
    w.put(kRecordingVersion);
    w.put(std::uint16_t{0});
    w.put(static_cast<std::uint32_t>(camera_block.size() + 4 + meta.size()));
    w.put_bytes(camera_block.data(), camera_block.size());
    w.put(claimed_meta_len);
    w.put_bytes(meta.data(), meta.size());
    w.put(detail::crc32(w.bytes().data(), w.bytes().size()));
    return w.bytes();
}

// ---- 10: JSON nesting and invalid UTF-8 ----------------------------------------------------

TEST(HostileJson, NestingIsBoundedAndStringsDoNotCount) {
    EXPECT_NO_THROW(check_json_depth(nested(kMaxJsonDepth), "x"));
    const auto msg = input_error([] { check_json_depth(nested(kMaxJsonDepth + 1), "meta.json"); });
    EXPECT_NE(msg.find("meta.json: JSON nested deeper than 64 levels (at byte 64)"), std::string::npos) << msg;
    EXPECT_NO_THROW(check_json_depth("{\"a\": \"" + std::string(1000, '[') + "\\\"[\"}", "x"));
    EXPECT_TRUE(parse_json_or_discarded(nested(100000)).is_discarded());
    EXPECT_THROW((void)parse_json(nested(100000), "x"), InputError);
    EXPECT_EQ(parse_json("{\"a\": [1, {\"b\": 2}]}", "x").at("a").at(1).at("b"), 2);
}

TEST(HostileJson, DumpReplacesInvalidUtf8) {
    const nlohmann::json j = {{"mesh", kLatin1Name}};
    EXPECT_THROW((void)j.dump(), nlohmann::json::type_error);  // what ended simulate and inspect
    EXPECT_EQ(dump_json(j), "{\"mesh\":\"Wirbels\xef\xbf\xbdule.ply\"}");
}

TEST(HostileJson, RecordingWithDeepMetadataIsRefusedByName) {
    test::TempDir dir;
    const auto path = dir / "deep.ereg";
    RecordingWriter(path, small_camera(), "{\"a\": " + nested(100000) + "}").close();
    const auto msg = input_error([&] { RecordingReader r(path); });
    EXPECT_NE(msg.find("deep.ereg (metadata): JSON nested deeper than 64 levels"), std::string::npos) << msg;

    const auto r = run("inspect --json " + q(path));  // was a stack overflow (SIGSEGV)
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("deep.ereg (metadata): JSON nested deeper"), std::string::npos) << r.out;
}

TEST(HostileJson, InspectJsonPrintsLatin1Metadata) {
    test::TempDir dir;
    const auto path = dir / "latin1.ereg";
    {
        RecordingWriter w(path, small_camera(), "{\"mesh\": \"" + kLatin1Name + "\"}");
        w.append(Frame::blank(8, 6));
        w.close();
    }
    const auto r = run("inspect --json " + q(path));  // was exit 1: type_error 316
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("frames"), 1);
    // Not valid JSON (nlohmann refuses invalid UTF-8), so shown as the text, the byte replaced.
    EXPECT_EQ(j.at("metadata"), "{\"mesh\": \"Wirbels\xef\xbf\xbdule.ply\"}");
}

TEST(HostileJson, SimulateAndInspectALatin1MeshName) {
    test::TempDir dir;
    std::filesystem::copy_file(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"), dir / kLatin1Name);
    auto r = run("simulate --model " + q(dir / kLatin1Name) + " --frames 2 -o " + q(dir / "s.ereg"));
    ASSERT_EQ(r.code, 0) << r.out;  // was exit 1: type_error 316 writing the metadata
    r = run("inspect --json " + q(dir / "s.ereg"));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(nlohmann::json::parse(r.out).at("metadata").at("mesh"), "Wirbels\xef\xbf\xbdule.ply");
}

// ---- 11: claimed sizes and non-finite values ------------------------------------------------

TEST(HostileRecording, FrameClaimingAHugeImageCostsNothing) {
    test::TempDir dir;
    const auto path = dir / "claims.ereg";
    {
        RecordingWriter w(path, small_camera());
        w.append(Frame::blank(8, 6));
        w.close();
    }
    // A 100-byte record with a valid CRC claiming 65535 x 16384 pixels (4.3 GB of images).
    detail::ByteWriter rec;
    rec.put_bytes("FRAM", 4);
    rec.put(std::uint32_t{0});
    rec.put(std::uint64_t{7});
    rec.put(std::int64_t{1000});
    rec.put(std::uint8_t{0});
    rec.put_bytes("\0\0\0", 3);
    rec.put(std::uint16_t{65535});
    rec.put(std::uint16_t{16384});
    rec.put_bytes(std::string(64, '\x11').data(), 64);
    auto& b = rec.bytes();
    const auto payload = static_cast<std::uint32_t>(b.size() - 8);
    std::memcpy(b.data() + 4, &payload, 4);
    rec.put(detail::crc32(b.data() + 4, b.size() - 4));
    {
        std::ofstream out(path, std::ios::binary | std::ios::app);
        out.write(reinterpret_cast<const char*>(rec.bytes().data()), static_cast<std::streamsize>(rec.bytes().size()));
    }
    const auto t0 = std::chrono::steady_clock::now();
    RecordingReader r(path);
    ASSERT_TRUE(r.next());
    EXPECT_FALSE(r.next());
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);  // was 17 s
    EXPECT_EQ(r.damage().corrupt_records, 1u);
}

TEST(HostileRecording, HeaderClaimsAreCheckedBeforeAllocating) {
    test::TempDir dir;
    const auto cam = serialize_camera(small_camera());
    write_bytes(dir / "meta.ereg", ereg_header(cam, 0xFFFFFFF0u, "{}"));
    auto msg = input_error([&] { RecordingReader r(dir / "meta.ereg"); });
    EXPECT_NE(msg.find("meta.ereg: the metadata claims 4294967280 bytes but the header holds 2"), std::string::npos) << msg;

    // A unit-ray table block claiming 65535 x 65535 rays (51 GB) in 5 bytes.
    detail::ByteWriter table;
    table.put(std::uint8_t{1});
    table.put(std::uint16_t{65535});
    table.put(std::uint16_t{65535});
    write_bytes(dir / "rays.ereg", ereg_header(table.bytes(), 2, "{}"));
    msg = input_error([&] { RecordingReader r(dir / "rays.ereg"); });
    EXPECT_NE(msg.find("rays.ereg (camera block): the camera block claims a 65535x65535 unit-ray table"), std::string::npos)
        << msg;

    // A pinhole block is 69 bytes whatever its size, but the model tabulates a ray per pixel.
    PinholeIntrinsics k;
    k.width = 100;
    k.height = 100;
    k.fx = k.fy = 50;
    auto pin = serialize_camera(PinholeCamera(k));
    const std::uint16_t huge = 65535;
    std::memcpy(pin.data() + 1, &huge, 2);
    std::memcpy(pin.data() + 3, &huge, 2);
    write_bytes(dir / "pinhole.ereg", ereg_header(pin, 2, "{}"));
    msg = input_error([&] { RecordingReader r(dir / "pinhole.ereg"); });
    EXPECT_NE(msg.find("pinhole camera of 65535x65535 is larger than 4096 on a side"), std::string::npos) << msg;
}

TEST(HostileRecording, Hl2ssUserDataClaimIsCheckedAgainstTheFile) {
    test::TempDir dir;
    detail::ByteWriter w;
    w.put_bytes("HL2SSV23", 8);
    w.put(std::uint16_t{3804});
    w.put(std::uint32_t{1u << 20});  // 1 MiB of user data claimed, 10 bytes there
    w.put_bytes("0123456789", 10);
    write_bytes(dir / "rm_depth_ahat.bin", w.bytes());
    const auto msg = input_error([&] { hl2ss::RecordingReader r(dir / "rm_depth_ahat.bin"); });
    EXPECT_NE(msg.find("rm_depth_ahat.bin: user data claims 1048576 bytes but the file has 24"), std::string::npos) << msg;
}

TEST(HostileMesh, PlyClaimingATrillionVerticesIsExit3) {
    test::TempDir dir;
    std::ofstream(dir / "huge.ply") << "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                                       "property float x\nproperty float y\nproperty float z\nend_header\n"
                                    << std::string(120, '\0');
    const auto msg = input_error([&] { (void)read_surface(dir / "huge.ply"); });
    EXPECT_NE(msg.find("huge.ply: the header claims 1000000000000 vertex rows (at least 12 bytes each) but the data is 120 bytes"),
              std::string::npos)
        << msg;
    std::ofstream(dir / "huge_ascii.ply") << "ply\nformat ascii 1.0\nelement vertex 1000000000000\n"
                                             "property float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "huge_ascii.ply"); }).find("claims 1000000000000 vertex rows"),
              std::string::npos);
    const auto r = run("prepare " + q(dir / "huge.ply") + " -o " + q(dir / "m.ply"));  // was exit 1: bad_alloc
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("huge.ply"), std::string::npos) << r.out;
}

TEST(HostileMesh, PlyFaceIndexBeyondIntIsRefused) {
    test::TempDir dir;
    std::ofstream(dir / "f.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                    "property float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n"
                                    "0 0 0\n1 0 0\n0 1 0\n3 0 1 1e30\n";
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "f.ply"); }).find("f.ply: vertex index"), std::string::npos);
}

TEST(HostileMesh, PlyListLengthThatIsNotANumberIsRefused) {
    // Found by fuzz_mesh in CI: a float list-length type reading NaN passed `n < 0 || n > 1e6`
    // and was cast to an integer (undefined behaviour).
    test::TempDir dir;
    std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list float int vertex_indices\nend_header\n";
    ply += std::string(36, '\0');  // three vertices at the origin
    const float nan = std::numeric_limits<float>::quiet_NaN();
    ply.append(reinterpret_cast<const char*>(&nan), 4);  // the face's list length (little-endian host)
    ply += std::string(12, '\0');
    std::ofstream(dir / "n.ply", std::ios::binary) << ply;
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "n.ply"); }).find("n.ply: implausible list length in face 0"),
              std::string::npos);
}

void write_stl_triangles(const std::filesystem::path& p, const std::vector<std::array<float, 9>>& tris) {
    detail::ByteWriter w;
    w.put_bytes(std::string(80, ' ').data(), 80);
    w.put(static_cast<std::uint32_t>(tris.size()));
    for (const auto& t : tris) {
        const float normal[3] = {0, 0, 1};
        w.put_bytes(normal, 12);
        w.put_bytes(t.data(), 36);
        w.put(std::uint16_t{0});
    }
    write_bytes(p, w.bytes());
}

TEST(HostileMesh, StlWithNonFiniteCornersIsRefusedLikePly) {
    test::TempDir dir;
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const std::array<float, 9> good = {0, 0, 0, 10, 0, 0, 0, 10, 0};
    write_stl_triangles(dir / "nan.stl", {good, {0, 0, 0, nan, 0, 0, 0, 10, 0}});
    auto msg = input_error([&] { (void)read_surface(dir / "nan.stl"); });
    EXPECT_NE(msg.find("nan.stl: triangle 1 has a corner that is not finite"), std::string::npos) << msg;
    write_stl_triangles(dir / "inf.stl", {good, good, {0, 0, 0, 10, 0, 0, 0, inf, 0}});
    msg = input_error([&] { (void)read_surface(dir / "inf.stl"); });
    EXPECT_NE(msg.find("inf.stl: triangle 2 has a corner that is not finite"), std::string::npos) << msg;
    write_stl_triangles(dir / "ok.stl", {good});
    EXPECT_EQ(read_mesh(dir / "ok.stl").vertices.size(), 3u);
}

TEST(HostileMesh, PcdClaimsAndNonFinitePointsAreRefused) {
    test::TempDir dir;
    const std::string head = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
    std::ofstream(dir / "huge.pcd") << head << "WIDTH 1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA binary\n"
                                    << std::string(24, '\0');
    auto msg = input_error([&] { (void)read_surface(dir / "huge.pcd"); });
    EXPECT_NE(msg.find("huge.pcd: PCD WIDTH 1000000000000 is implausibly large"), std::string::npos) << msg;
    std::ofstream(dir / "wide.pcd") << head << "WIDTH 100000000000\nHEIGHT 1\nPOINTS 100000000000\nDATA binary\n"
                                    << std::string(24, '\0');
    msg = input_error([&] { (void)read_surface(dir / "wide.pcd"); });
    EXPECT_NE(msg.find("wide.pcd: PCD header claims an implausible size"), std::string::npos) << msg;
    std::ofstream(dir / "more.pcd") << head << "WIDTH 1000\nHEIGHT 1\nPOINTS 1000\nDATA binary\n" << std::string(24, '\0');
    msg = input_error([&] { (void)read_surface(dir / "more.pcd"); });
    EXPECT_NE(msg.find("more.pcd: the PCD header claims 1000 points (12 bytes each at least) but the data is 24 bytes"),
              std::string::npos)
        << msg;
    std::ofstream(dir / "nan.pcd") << head << "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\nnan 0 0\n";
    msg = input_error([&] { (void)read_surface(dir / "nan.pcd"); });
    EXPECT_NE(msg.find("nan.pcd: vertex 1 is not finite"), std::string::npos) << msg;
    std::ofstream(dir / "ok.pcd") << head << "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n";
    EXPECT_EQ(read_surface(dir / "ok.pcd").cloud.size(), 2u);

    // binary_compressed (LZF, field by field): x literal, y a back reference to x, z literal.
    detail::ByteWriter lzf;
    const float xs[2] = {1, 4}, zs[2] = {3, 6};
    lzf.put(std::uint8_t{7});
    lzf.put_bytes(xs, 8);
    lzf.put(std::uint8_t{192});
    lzf.put(std::uint8_t{7});
    lzf.put(std::uint8_t{7});
    lzf.put_bytes(zs, 8);
    {
        std::ofstream out(dir / "lzf.pcd", std::ios::binary);
        out << head << "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n";
        const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(lzf.bytes().size()), 24};
        out.write(reinterpret_cast<const char*>(sizes), 8);
        out.write(reinterpret_cast<const char*>(lzf.bytes().data()), static_cast<std::streamsize>(lzf.bytes().size()));
    }
    const auto c = read_surface(dir / "lzf.pcd").cloud;
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c.points[1], Vec3(4, 4, 6));
    // The same stream claiming a 10^9-byte expansion is refused before anything is allocated.
    std::ofstream(dir / "bomb.pcd") << head << "WIDTH 83333333\nHEIGHT 1\nPOINTS 83333333\nDATA binary_compressed\n"
                                    << std::string("\x14\0\0\0\xfc\xc9\x9a\x3b", 8) << std::string(20, '\x01');
    msg = input_error([&] { (void)read_surface(dir / "bomb.pcd"); });
    EXPECT_NE(msg.find("bomb.pcd: PCD compressed block claims 20 -> 999999996 bytes"), std::string::npos) << msg;
}

TEST(HostileMesh, ObjIndicesAndValuesAreChecked) {
    test::TempDir dir;
    std::ofstream(dir / "big.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n";
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "big.obj"); }).find("big.obj:4: malformed face index"),
              std::string::npos);
    std::ofstream(dir / "far.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "far.obj"); }).find("far.obj: face 0 refers to vertex 3"),
              std::string::npos);
    std::ofstream(dir / "inf.obj") << "v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n";
    EXPECT_NE(input_error([&] { (void)read_surface(dir / "inf.obj"); }).find("inf.obj"), std::string::npos);
}

TEST(HostileCamera, ClaimedShapesAndSizesAreBounded) {
    test::TempDir dir;
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999, 3), }";
    header += std::string(63 - (10 + header.size()) % 64, ' ') + "\n";
    std::vector<std::uint8_t> npy = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, static_cast<std::uint8_t>(header.size()), 0};
    npy.insert(npy.end(), header.begin(), header.end());
    write_bytes(dir / "rays.npy", npy);  // was an uncaught std::out_of_range (exit 1)
    auto msg = input_error([&] { (void)load_camera(dir / "rays.npy"); });
    EXPECT_NE(msg.find("rays.npy: unit-ray table shape"), std::string::npos) << msg;

    std::ofstream(dir / "cam.json") << R"({"model": "pinhole", "width": 1e300, "height": 480, "fx": 500, "fy": 500, "cx": 320, "cy": 240})";
    msg = input_error([&] { (void)load_camera(dir / "cam.json"); });  // was undefined behaviour (double -> int)
    EXPECT_NE(msg.find("cam.json: width must be a whole number from 1 to 4096"), std::string::npos) << msg;

    std::ofstream(dir / "deep.json") << nested(100000);
    msg = input_error([&] { (void)load_camera(dir / "deep.json"); });
    EXPECT_NE(msg.find("deep.json: JSON nested deeper than 64 levels"), std::string::npos) << msg;
}

TEST(HostileCamera, RaysInTheImagePlaneAreHoles) {
    // Found by fuzz_camera_files: a ray with z = 1e-40 has x/z = inf, which sized the inverse
    // grid to infinity and cast NaN to int (undefined behaviour).
    std::vector<Eigen::Vector3f> rays = {Vec3(-0.1, -0.1, 1).normalized().cast<float>(), Vec3(0.1, -0.1, 1).normalized().cast<float>(),
                                         Vec3(-0.1, 0.1, 1).normalized().cast<float>(), Eigen::Vector3f(1, 0, 1e-40f)};
    const UnitRayTableCamera cam(2, 2, rays);
    EXPECT_EQ(cam.pixel_rays()[3], Eigen::Vector3f::Zero());
    EXPECT_NEAR(cam.pixel_rays()[0].norm(), 1.0f, 1e-6f);
    EXPECT_THROW(UnitRayTableCamera(2, 2, std::vector<Eigen::Vector3f>(4, Eigen::Vector3f(1, 0, 1e-40f))), std::invalid_argument);
}

// ---- 12: farthest-point sampling is near-linear and unchanged -------------------------------

std::vector<std::size_t> all_pairs_fps(const std::vector<Vec3>& points, std::size_t count, double* radius) {
    std::vector<std::size_t> chosen;
    std::vector<double> d2(points.size(), std::numeric_limits<double>::infinity());
    std::size_t next = 0;
    double radius2 = 0;
    for (std::size_t k = 0; k < count; ++k) {
        chosen.push_back(next);
        const Vec3 c = points[next];
        double best = -1.0;
        std::size_t best_i = next;
        for (std::size_t i = 0; i < points.size(); ++i) {
            const double d = (points[i] - c).squaredNorm();
            if (d < d2[i]) d2[i] = d;
            if (d2[i] > best) {
                best = d2[i];
                best_i = i;
            }
        }
        radius2 = best;
        next = best_i;
    }
    *radius = std::sqrt(radius2);
    return chosen;
}

TEST(FarthestPoint, ChoosesExactlyWhatTheAllPairsLoopChose) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-50, 50);
    std::vector<Vec3> points;
    for (int i = 0; i < 6000; ++i) points.emplace_back(u(rng), u(rng), 0.2 * u(rng));
    // Ties and duplicates: a lattice (equal distances everywhere) and repeated points.
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j) points.emplace_back(10.0 * i, 10.0 * j, 80.0);
    for (int i = 0; i < 50; ++i) points.push_back(points[static_cast<std::size_t>(i) * 7]);
    for (std::size_t count : {1u, 2u, 700u, 6150u, 7000u}) {
        double r_new = -1, r_old = -2;
        const auto fast = farthest_point_sample(points, count, 0, &r_new);
        const auto slow = all_pairs_fps(points, std::min(count, points.size()), &r_old);
        EXPECT_EQ(fast, slow) << count;
        EXPECT_EQ(r_new, r_old) << count;
    }
}

// Its speed is measured by `prepare` on real meshes (docs/benchmarks.md, "easyreg prepare:
// thinning time"), not by a timed unit test: under the sanitizers it is 5x slower.
TEST(FarthestPoint, ReportsProgressOnALargeCandidateSet) {
    std::mt19937 rng(5);
    std::normal_distribution<double> g(0, 1);
    std::vector<Vec3> points;  // a sphere's surface, 100 mm across: like a prepare candidate set
    for (int i = 0; i < 300000; ++i) points.push_back(50.0 * Vec3(g(rng), g(rng), g(rng)).normalized());
    std::size_t last = 0, calls = 0;
    const auto idx = farthest_point_sample(points, 30000, 0, nullptr, [&](std::size_t done, std::size_t total) {
        EXPECT_GT(done, last);
        EXPECT_EQ(total, 30000u);
        last = done;
        ++calls;
    });
    EXPECT_EQ(idx.size(), 30000u);
    EXPECT_EQ(std::set<std::size_t>(idx.begin(), idx.end()).size(), idx.size());  // no point twice
    EXPECT_EQ(last, 30000u);
    EXPECT_GE(calls, 29u);
}

}  // namespace
}  // namespace easyreg
