// The easyreg binary end to end: prepare -> simulate -> inspect -> export on real data, and
// the exit codes and messages for the mistakes users make.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <csignal>
#include <thread>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <algorithm>
#include <nlohmann/json.hpp>

#include "easyreg/sim/sensor_model.hpp"
#include "easyreg/core/frame_cloud.hpp"
#include "easyreg/core/median_frame.hpp"
#include "easyreg/io/depth_correction_io.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/raycast.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/net/socket.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

using Run = test::CliRun;
Run run(const std::string& args) { return test::run_cli(args); }
std::string q(const std::filesystem::path& p) { return test::quoted(p); }

TEST(Cli, PrepareSimulateInspectExportOnTheBundledSpine) {
    test::TempDir dir;
    const auto mesh = test::bundled_data("spine_lumbar_L1-L5_vhm.ply");
    auto r = run("prepare " + q(mesh) + " -o " + q(dir / "spine.ply") + " --points 3000");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(read_point_cloud_ply(dir / "spine.ply").size(), 3000u);

    r = run("simulate --model " + q(mesh) + " -o " + q(dir / "s.ereg") + " --frames 12 --seed 4");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "s.ereg.partial"));

    r = run("inspect --json " + q(dir / "s.ereg"));
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("frames"), 12);
    EXPECT_NEAR(j.at("fps").get<double>(), 45.0, 0.01);
    EXPECT_NEAR(j.at("duration_s").get<double>(), 11 / 45.0, 1e-6);
    EXPECT_EQ(j.at("has_ground_truth"), true);
    EXPECT_EQ(j.at("damaged_tail"), false);
    EXPECT_GT(j.at("valid_pixel_fraction").get<double>(), 0.3);
    EXPECT_LT(j.at("valid_pixel_fraction").get<double>(), 0.8);
    EXPECT_EQ(j.at("metadata").at("seed"), 4);

    r = run("export " + q(dir / "s.ereg") + " --frame 11 --stride 2 --normals -o " + q(dir / "f.ply"));
    ASSERT_EQ(r.code, 0) << r.out;
    const auto cloud = read_point_cloud_ply(dir / "f.ply");
    EXPECT_GT(cloud.size(), 15000u);
    EXPECT_TRUE(cloud.has_normals());

    // A recording cut short still inspects, and says so.
    std::filesystem::resize_file(dir / "s.ereg", std::filesystem::file_size(dir / "s.ereg") - 5000);
    r = run("inspect --json " + q(dir / "s.ereg"));
    ASSERT_EQ(r.code, 0) << r.out;
    const auto k = nlohmann::json::parse(r.out);
    EXPECT_EQ(k.at("frames"), 11);
    EXPECT_EQ(k.at("damaged_tail"), true);
}

TEST(Cli, BenchGlobalWritesTheDocumentedKeys) {
    test::TempDir dir;
    std::filesystem::create_directories(dir / "meshes");
    std::filesystem::copy_file(test::shared_data("vertebra_L3_vhm.ply"), dir / "meshes" / "vertebra.ply");
    std::filesystem::copy_file(test::shared_data("bunny.ply"), dir / "meshes" / "bunny.ply");  // metres: skipped
    const auto r = run("bench global --meshes " + q(dir / "meshes") + " --trials 1 --no-ablation --json " +
                       q(dir / "b.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(dir / "b.json");
    const auto j = nlohmann::json::parse(in);
    for (const auto* scope : {&j.at("overall"), &j.at("meshes").at("vertebra.ply"), &j.at("sets").at("so3")}) {
        EXPECT_EQ(scope->at("trials"), scope == &j.at("sets").at("so3") ? 1 : 2);  // 1 per set
        for (const char* key : {"success_rate", "wrong_but_valid", "flagged_failures", "median_time_ms",
                                "p95_time_ms", "median_rotation_error_deg", "median_translation_error_mm"})
            EXPECT_TRUE(scope->contains(key)) << key;
        EXPECT_EQ(scope->at("wrong_but_valid"), 0);
        for (const char* stage : {"normals", "descriptors", "matching", "clique", "rotation", "translation", "total"})
            EXPECT_GT(scope->at("stages").at(stage).at("median_ms").get<double>(), -1.0) << stage;
    }
    EXPECT_TRUE(j.at("skipped").contains("bunny.ply"));
    EXPECT_EQ(run("bench global --trials 0").code, 2);
    EXPECT_EQ(run("bench").code, 2);
}

TEST(Cli, BenchIcpWritesScoresAndAPlot) {
    // One real mesh, a small global set, the quick protocol (6 pairs), two of our methods and
    // every library row: the documented keys, scores in [0, 100], an SVG a browser can show.
    test::TempDir dir;
    const auto r = run("bench icp --quick --points 1500 --meshes " + q(test::shared_data("vertebra_L3_vhm.ply")) +
                       " --methods robust_point_to_plane fast_icp pcl_icp open3d_point_to_plane --json " +
                       q(dir / "i.json") + " --plot " + q(dir / "i.svg"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(dir / "i.json");
    const auto j = nlohmann::json::parse(in);
    const auto& m = j.at("methods");
    ASSERT_TRUE(m.contains("robust_point_to_plane") && m.contains("fast_icp") && m.contains("pcl_icp")) << m.dump();
    for (const auto& [name, row] : m.items()) {
        for (const char* key : {"median_rmse_mm", "median_time_ms", "registration_score", "tracking_score"})
            ASSERT_TRUE(row.contains(key)) << name << " " << key;
        EXPECT_EQ(row.at("pairs"), 6) << name;
        EXPECT_GE(row.at("registration_score").get<double>(), 0.0);
        EXPECT_LE(row.at("registration_score").get<double>(), 100.0);
        EXPECT_TRUE(row.at("conditions").at("sigma_0.33").at("overlap_0.6").contains("rmse_by_rotation_mm"));
    }
    // At 0-60 deg and 60 % overlap robust point-to-plane is near the 0.33 mm noise floor.
    EXPECT_LT(m.at("robust_point_to_plane").at("conditions").at("sigma_0.33").at("overlap_0.6")
                  .at("rmse_by_rotation_mm").at("0").get<double>(), 0.5);
    std::ifstream svg(dir / "i.svg");
    const std::string text((std::istreambuf_iterator<char>(svg)), {});
    EXPECT_EQ(text.rfind("<svg", 0), 0u);
    EXPECT_NE(text.find("robust_point_to_plane"), std::string::npos);
    EXPECT_EQ(run("bench icp --methods no_such_method --quick --no-baselines").code, 2);
    EXPECT_EQ(run("bench icp --points 10").code, 2);
}

TEST(Cli, BenchTrackingFollowsAMovingSpine) {
    test::TempDir dir;
    // The classic sensor model: the realistic one's figures are docs/benchmarks.md's.
    const auto r = run("bench tracking --seconds 1 --sensor classic --methods robust_point_to_plane --json " + q(dir / "t.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(dir / "t.json");
    const auto j = nlohmann::json::parse(in);
    const auto& row = j.at("methods").at("robust_point_to_plane");
    EXPECT_LT(row.at("median_translation_error_mm").get<double>(), 1.0);
    EXPECT_LT(row.at("median_rotation_error_deg").get<double>(), 0.5);
    EXPECT_EQ(row.at("frames_over_5mm"), 0);
    EXPECT_GT(j.at("motion").at("peak_speed_mm_s").get<double>(), 50.0);
    EXPECT_EQ(run("bench tracking --methods nonsense").code, 2);
}

TEST(Cli, CalibrateDepthCorrectionOnASimulatedRecording) {
    // The simulator's skin reads ~6 mm too far along every ray. Tool points: the true surface
    // under a sparse set of the measured pixels, as a tracked probe would touch it.
    test::TempDir dir;
    const auto mesh_path = test::bundled_data("spine_lumbar_L1-L5_vhm.ply");
    ASSERT_EQ(run("simulate --model " + q(mesh_path) + " --frames 3 --sensor classic -o " + q(dir / "s.ereg")).code, 0);
    RecordingReader reader(dir / "s.ereg");
    const auto rec = reader.next();
    ASSERT_TRUE(rec && rec->T_camera_model_truth);
    TriangleMesh mesh = read_mesh(mesh_path);
    const MeshRaycaster caster(mesh);
    const Pose T_model_camera = rec->T_camera_model_truth->inverse();
    const Vec3 centre_camera = *rec->T_camera_model_truth * bounding_box(mesh.vertices).center();
    std::ofstream csv(dir / "tool.csv");
    csv << "x,y,z\n";
    int written = 0;
    const auto& cam = reader.camera();
    for (int v = 0; v < cam.height(); v += 6)
        for (int u = 0; u < cam.width(); u += 6) {
            const std::uint16_t d = rec->frame.depth_mm[static_cast<std::size_t>(v) * cam.width() + u];
            const auto ray = cam.ray(u, v);
            if (!ray || d == 0 || d >= 4090) continue;
            const auto hit = caster.intersect(T_model_camera.translation(), T_model_camera.linear() * *ray);
            if (!hit) continue;
            const Vec3 truth = hit->t * *ray;
            if ((truth - centre_camera).norm() > 70.0 || std::abs(d - hit->t) > 12.0) continue;
            csv << truth.x() << "," << truth.y() << "," << truth.z() << "\n";
            ++written;
        }
    csv.close();
    ASSERT_GT(written, 40);
    std::ostringstream region;
    region << std::setprecision(17) << centre_camera.x() << "," << centre_camera.y() << "," << centre_camera.z() << ",70";
    const auto r = run("calibrate depth-correction --recording " + q(dir / "s.ereg") + " --tool-points " +
                       q(dir / "tool.csv") + " --region " + region.str() + " -o " + q(dir / "c.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    std::cout << r.out;
    std::ifstream in(dir / "c.json");
    const auto j = nlohmann::json::parse(in);
    EXPECT_GT(j.at("reduction").get<double>(), 0.7) << r.out;
    EXPECT_GT(j.at("before").at("median_mm").get<double>(), 3.0) << r.out;
    EXPECT_LT(j.at("after").at("median_mm").get<double>(), 1.0) << r.out;
    // One fit: the server's (TOOL_POINTS, pairing along rays) on the median of the same frames
    // gives the very correction the command wrote.
    {
        RecordingReader again(dir / "s.ereg");
        std::vector<Frame> frames;
        while (const auto f = again.next()) frames.push_back(f->frame);
        std::vector<Vec3> tool;
        std::ifstream points(dir / "tool.csv");
        std::string line;
        std::getline(points, line);  // header
        for (double x, y, z; std::getline(points, line);) {
            std::replace(line.begin(), line.end(), ',', ' ');
            std::istringstream(line) >> x >> y >> z;
            tool.emplace_back(x, y, z);
        }
        const DepthCorrectionFit served = fit_depth_correction_along_rays(
            median_depth_frame(frames), again.camera(), tool, SphereRegion{centre_camera, 70.0});
        const DepthCorrection written_fit = load_depth_correction(dir / "c.json");
        EXPECT_TRUE(written_fit.T_corrected_measured.isApprox(served.correction.T_corrected_measured, 1e-9));
    }
    // Mistakes: a malformed region, a tool-point file with a bad line, too few points.
    EXPECT_EQ(run("calibrate depth-correction --recording " + q(dir / "s.ereg") + " --tool-points " +
                  q(dir / "tool.csv") + " --region 1,2,3 -o " + q(dir / "x.json")).code, 2);
    std::ofstream(dir / "bad.csv") << "1,2,3\nfour,5,6\n";
    auto bad = run("calibrate depth-correction --recording " + q(dir / "s.ereg") + " --tool-points " + q(dir / "bad.csv") +
                   " -o " + q(dir / "x.json"));
    EXPECT_EQ(bad.code, 3);
    EXPECT_NE(bad.out.find("bad.csv:2"), std::string::npos) << bad.out;
    std::ofstream(dir / "two.csv") << "0,0,500\n1,0,500\n";
    EXPECT_EQ(run("calibrate depth-correction --recording " + q(dir / "s.ereg") + " --tool-points " + q(dir / "two.csv") +
                  " -o " + q(dir / "x.json")).code, 3);
    EXPECT_FALSE(std::filesystem::exists(dir / "x.json"));
    const auto fov = run("calibrate fov " + q(test::bundled_data("ahat/ahat_lut_sttar.npy")));
    EXPECT_EQ(fov.code, 0) << fov.out;
    EXPECT_NE(fov.out.find(" x "), std::string::npos);
}

TEST(Cli, CalibrateIntrinsicsOnOpenCvsPhotographs) {
    test::TempDir dir;
    const std::filesystem::path data = "/usr/share/doc/opencv-doc/examples/data";
    std::string files;
    for (int i = 1; i <= 14; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "left%02d.jpg", i);
        if (std::filesystem::exists(data / name)) files += " " + q(data / name);
    }
    ASSERT_FALSE(files.empty()) << "apt-get install opencv-doc";
    const auto r = run("calibrate intrinsics --images" + files + " --board 9x6 --square-mm 25 -o " + q(dir / "cam.yaml") +
                       " --json " + q(dir / "rep.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("held out"), std::string::npos) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "cam_coverage.png"));
    std::ifstream in(dir / "rep.json");
    const auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j.at("evaluation").at("images"), 3);
    EXPECT_NEAR(j.at("camera").at("fx").get<double>(), 536.0, 10.0);
    // The YAML is a camera file every other command accepts.
    const auto fov = run("calibrate fov " + q(dir / "cam.yaml"));
    EXPECT_EQ(fov.code, 0) << fov.out;
    EXPECT_NE(fov.out.find("pinhole"), std::string::npos) << fov.out;
    // Extrinsics between the left and right cameras of the same sample set.
    std::string rights, pairs;
    for (int i = 1; i <= 14; ++i) {
        char l[32], r2[32];
        std::snprintf(l, sizeof l, "left%02d.jpg", i);
        std::snprintf(r2, sizeof r2, "right%02d.jpg", i);
        if (!std::filesystem::exists(data / l)) continue;
        rights += " " + q(data / r2);
        pairs += " " + q((data / l).string() + "," + (data / r2).string());
    }
    ASSERT_EQ(run("calibrate intrinsics --images" + rights + " --board 9x6 --square-mm 25 -o " + q(dir / "right.yaml")).code, 0);
    const auto ex = run("calibrate extrinsics --rgb " + q(dir / "cam.yaml") + " --ahat " + q(dir / "right.yaml") +
                        " --board 9x6 --square-mm 25 --pairs" + pairs + " -o " + q(dir / "T.json"));
    ASSERT_EQ(ex.code, 0) << ex.out;
    std::ifstream tin(dir / "T.json");
    const auto t = nlohmann::json::parse(tin);
    EXPECT_NEAR(t.at("T_ahat_rgb").at(3).get<double>(), -83.6, 2.0);  // the sample rig's baseline along x
    EXPECT_LT(t.at("rmse_rgb_in_ahat_px").get<double>(), 1.0);
    EXPECT_EQ(run("calibrate extrinsics --rgb " + q(dir / "cam.yaml") + " --ahat " + q(dir / "right.yaml") +
                  " --board 9x6 --square-mm 25 --pairs nocomma.jpg -o " + q(dir / "T2.json")).code, 2);
    EXPECT_EQ(run("calibrate intrinsics --images" + files + " --board 9-6 --square-mm 25 -o x.yaml").code, 2);
    EXPECT_EQ(run("calibrate intrinsics --images" + files + " --board 9x6 --square-mm 25 --camera-model omnidir -o x.yaml").code, 2);
    const auto none = run("calibrate intrinsics --images " + q(data / "left01.jpg") + " --board 7x7 --square-mm 25 -o " +
                          q(dir / "x.yaml"));
    EXPECT_EQ(none.code, 3) << none.out;
    EXPECT_NE(none.out.find("found in 0 of 1"), std::string::npos) << none.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.yaml"));
}

TEST(Cli, ExitCodesMeanSomething) {
    test::TempDir dir;
    EXPECT_EQ(run("").code, 2);
    EXPECT_EQ(run("frobnicate").code, 2);
    EXPECT_EQ(run("prepare").code, 2);
    EXPECT_EQ(run("prepare --help").code, 0);
    EXPECT_EQ(run("prepare " + q(test::bundled_data("spine_lumbar_L1-L5_vhm.ply")) + " -o x.ply --units inch").code, 2);

    // The bunny is in metres: refused as mm with the fix in the message, accepted with --units m.
    const auto bunny = test::shared_data("bunny.ply");
    auto r = run("prepare " + q(bunny) + " -o " + q(dir / "b.ply"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("--units m"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "b.ply"));
    EXPECT_EQ(run("prepare " + q(bunny) + " --units m -o " + q(dir / "b.ply")).code, 0);

    std::ofstream(dir / "junk.ply") << "ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nend_header\n";
    r = run("prepare " + q(dir / "junk.ply") + " -o " + q(dir / "j.ply"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("junk.ply"), std::string::npos);

    std::ofstream(dir / "s.json") << R"({"anatomy": {"materia": "skin"}})";
    r = run("simulate --model " + q(test::bundled_data("spine_lumbar_L1-L5_vhm.ply")) + " --scenario " +
            q(dir / "s.json") + " -o " + q(dir / "s.ereg"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("materia"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir / "s.ereg"));

    r = run("prepare " + q(test::bundled_data("spine_lumbar_L1-L5_vhm.ply")) + " -o /nonexistent-dir/x.ply");
    EXPECT_EQ(r.code, 4) << r.out;
}

}  // namespace
}  // namespace easyreg

namespace easyreg {
namespace {

TEST(Cli, ServeAndSimulateConnectOverLoopbackThenReplay) {
    test::TempDir dir;
    const auto mesh = test::bundled_data("spine_lumbar_L1-L5_vhm.ply");
    const auto log = dir / "serve.log";
    const auto rec = dir / "served.ereg";
    // The server in the background on a free port, stopping itself after 40 s at the latest.
    const std::string serve = std::string(EASYREG_BINARY) + " serve --model " + q(mesh) + " --port 0 --max-seconds 40 --record " +
                              q(rec) + " > " + q(log) + " 2>&1 & echo $!";
    FILE* p = popen(serve.c_str(), "r");
    ASSERT_NE(p, nullptr);
    int pid = 0;
    ASSERT_EQ(fscanf(p, "%d", &pid), 1);
    pclose(p);
    int port = 0;
    for (int i = 0; i < 300 && port == 0; ++i) {
        std::ifstream in(log);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const auto at = text.find("listening on 127.0.0.1:");
        if (at != std::string::npos) port = std::atoi(text.c_str() + at + 23);
        else std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_GT(port, 0) << "the server did not say where it listens";
    auto r = run("simulate --model " + q(mesh) + " --frames 90 --connect 127.0.0.1:" + std::to_string(port) + " --json " +
                 q(dir / "report.json"));
    kill(pid, SIGINT);
    for (int i = 0; i < 100 && kill(pid, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(dir / "report.json");
    const auto report = nlohmann::json::parse(in);
    EXPECT_GE(report["tracking"]["tracked_frames"].get<int>(), 40);
    EXPECT_LT(report["tracking"]["translation_error_mm"]["median"].get<double>(), 1.0);
    EXPECT_EQ(report["tracking"]["wrong_but_tracking"].get<int>(), 0);
    std::ifstream slog(log);
    const std::string server_log((std::istreambuf_iterator<char>(slog)), std::istreambuf_iterator<char>());
    EXPECT_NE(server_log.find("recording"), std::string::npos) << server_log;
    // The 1 Hz status line: hence 2 s of frames (a 1 s session ended before the first tick once in CI).
    EXPECT_NE(server_log.find(" fps  processed "), std::string::npos) << server_log;
    EXPECT_NE(server_log.find("frames received 90,"), std::string::npos) << server_log;  // the closing summary

    // The served recording replays through the same pipeline.
    r = run("replay " + q(rec) + " --model " + q(mesh) + " --poses " + q(dir / "poses.jsonl"));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("replayed 90 frames"), std::string::npos) << r.out;
    std::ifstream poses(dir / "poses.jsonl");
    int tracking = 0, lines = 0;
    for (std::string line; std::getline(poses, line); ++lines)
        tracking += nlohmann::json::parse(line)["state"] == "TRACKING";
    EXPECT_EQ(lines, 90);
    EXPECT_GE(tracking, 40);
}

TEST(Cli, ServeReplayAndSimulateConnectRefuseMistakes) {
    test::TempDir dir;
    const auto mesh = test::bundled_data("spine_lumbar_L1-L5_vhm.ply");
    auto r = run("serve --model " + q(mesh) + " --bind 0.0.0.0 --port 0 --max-seconds 1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("--token"), std::string::npos) << r.out;
    {
        std::ofstream(dir / "bad.json") << R"({"gate": {"max_rmse": 2}})";
    }
    r = run("serve --model " + q(mesh) + " --port 0 --max-seconds 1 --config " + q(dir / "bad.json"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("gate.max_rmse"), std::string::npos) << r.out;
    r = run("simulate --model " + q(mesh) + " --frames 2");
    EXPECT_EQ(r.code, 2) << r.out;
    r = run("simulate --model " + q(mesh) + " --frames 2 --connect localhost");
    EXPECT_EQ(r.code, 2) << r.out;
    r = run("simulate --model " + q(mesh) + " --frames 2 --connect 127.0.0.1:1");  // nobody listens
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("cannot connect"), std::string::npos) << r.out;
    {
        std::ofstream(dir / "cloud.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                            "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    }
    // A recording without retro-reflective tape: eval depth-accuracy says so (exit 3).
    ASSERT_EQ(run("simulate --model " + q(mesh) + " --frames 1 -o " + q(dir / "skin.ereg")).code, 0);
    r = run("eval depth-accuracy " + q(dir / "skin.ereg"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("no retro-reflective patch"), std::string::npos) << r.out;
    EXPECT_EQ(run("eval").code, 2);
    r = run("replay " + q(dir / "cloud.ply") + " --model " + q(mesh));
    EXPECT_EQ(r.code, 3) << r.out;  // not a recording
    r = run("serve --model " + q(dir / "cloud.ply") + " --port 0 --max-seconds 1");
    EXPECT_EQ(r.code, 3) << r.out;  // a cloud without normals is not a model
    EXPECT_NE(r.out.find("prepare"), std::string::npos) << r.out;
    // hl2ss recordings: imported with the device's calibration folder; refused by name otherwise.
    const auto hl2ss = std::filesystem::path(EASYREG_SHARED_DATA_DIR).parent_path() / "peer-data" / "hl2ss" / "spine_moving";
    r = run("import-hl2ss " + q(hl2ss / "rm_depth_ahat.bin") + " --calibration " + q(hl2ss / "calibration") + " -o " +
            q(dir / "imported.ereg"));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("imported 30 frames (0 without a rig pose)"), std::string::npos) << r.out;
    r = run("inspect " + q(hl2ss / "rm_depth_ahat.bin") + " --hl2ss-calibration " + q(hl2ss / "calibration"));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("frames        30 over"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("head pose     30 of 30"), std::string::npos) << r.out;
    r = run("export " + q(hl2ss / "rm_depth_ahat.bin") + " --hl2ss-calibration " + q(hl2ss / "calibration") +
            " --frame 29 --stride 4 -o " + q(dir / "hl2ss29.ply"));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "hl2ss29.ply"));
    r = run("replay " + q(hl2ss / "rm_depth_ahat.bin") + " --model " + q(mesh));
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("--hl2ss-calibration"), std::string::npos) << r.out;
    r = run("import-hl2ss " + q(dir / "skin.ereg") + " --calibration " + q(hl2ss / "calibration") + " -o " + q(dir / "x.ereg"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("not an hl2ss recording"), std::string::npos) << r.out;
    // OpenIGTLink beyond loopback runs, with a warning that it has no authentication; a port
    // another program holds is an error naming the address.
    r = run("serve --model " + q(mesh) + " --port 0 --max-seconds 1 --igtl-port 0 --igtl-bind 0.0.0.0");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("no authentication"), std::string::npos) << r.out;
    net::detail::Fd holder = net::detail::listen_tcp("127.0.0.1", 0);
    const int held = net::detail::local_port(holder.get());
    r = run("serve --model " + q(mesh) + " --port 0 --max-seconds 1 --igtl-port " + std::to_string(held));
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("127.0.0.1:" + std::to_string(held)), std::string::npos) << r.out;
}

TEST(Cli, ServeRefusesAtStartWhatWouldLoseARecordingOrExposeTheSession) {
    test::TempDir dir;
    const auto mesh = test::bundled_data("spine_lumbar_L1-L5_vhm.ply");
    const std::string serve = "serve --model " + q(mesh) + " --port 0 --max-seconds 1 ";
    // An existing recording (a crash, then the same command line): refused, untouched.
    const auto rec = dir / "op.ereg";
    std::ofstream(rec) << "a 442 MB recording";
    auto r = run(serve + "--record " + q(rec));
    EXPECT_EQ(r.code, 4) << r.out;
    EXPECT_NE(r.out.find("--overwrite"), std::string::npos) << r.out;
    std::ifstream in(rec);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "a 442 MB recording");
    // An unwritable path: exit 4 at start, not "recording to ..." and nothing recorded.
    r = run(serve + "--record " + q(dir / "missing" / "x.ereg"));
    EXPECT_EQ(r.code, 4) << r.out;
    // Weak tokens, and one from a file (not visible in ps).
    r = run(serve + "--token ' '");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("white space"), std::string::npos) << r.out;
    r = run(serve + "--token abc");
    EXPECT_EQ(r.code, 2) << r.out;
    std::ofstream(dir / "token") << "a-long-enough-token\n";
    r = run(serve + "--bind 0.0.0.0 --token-file " + q(dir / "token"));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("token required"), std::string::npos) << r.out;
    ::setenv("EASYREG_TOKEN", "from-the-environment", 1);
    r = run(serve + "--bind 0.0.0.0");
    ::unsetenv("EASYREG_TOKEN");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("token required"), std::string::npos) << r.out;
    // A nonsense config value, named.
    std::ofstream(dir / "c.json") << R"({"server": {"send_timeout_s": -1}})";
    r = run(serve + "--config " + q(dir / "c.json"));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("server.send_timeout_s"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace easyreg
