// easyreg simulate --model MESH -o REC.ereg: render a HoloLens 2 AHAT session to a recording.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli_common.hpp"
#include "token_options.hpp"
#include "easyreg/io/file_util.hpp"
#include "easyreg/io/json_codec.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/recording.hpp"
#include "easyreg/session/events_file.hpp"
#include "easyreg/sim/hl2ss_emulator.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/sim/simulator.hpp"
#include "easyreg/io/json_text.hpp"

namespace easyreg::cli {
namespace {

struct SimulateArgs {
    std::string mesh;
    std::string scenario;
    std::string output;
    std::string camera;
    std::string units = "mm";
    int frames = -1;
    long long seed = -1;
    std::string sensor;  ///< --sensor PRESET: replaces the scenario's sensor model
    // --connect: play the headset to a server instead of writing a recording
    std::string connect, token, json;
    TokenArgs token_args;
    std::string user_inputs;  ///< with -o: the simulated user's region and tool points (events file)
    int repeat = 1;
    int tool_points = 100;
    bool no_roi = false, no_tool_points = false, no_camera = false;
    int serve_hl2ss = -1;  ///< --serve-hl2ss PORT: act as the headset's hl2ss app
    double max_seconds = 0.0;
};

int run_serve_hl2ss(const SimulateArgs& a, const TriangleMesh& mesh, const CameraModel& camera, const sim::Scenario& sc) {
    const sim::Simulator simulator(mesh, camera, sc);
    sim::Hl2ssEmulatorOptions o;
    o.port = a.serve_hl2ss;
    o.repeat = a.repeat;
    sim::Hl2ssEmulator emulator(simulator, camera, o);
    spdlog::info("hl2ss emulator: RM Depth AHAT on 127.0.0.1:{} ({} frames at {} Hz, lossless profile only)", emulator.port(),
                 sc.frames, sc.fps);
    emulator.start_in_background();
    const auto t0 = std::chrono::steady_clock::now();
    while (a.max_seconds <= 0 || std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < a.max_seconds)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    emulator.stop();
    std::cout << "served " << emulator.streams_served() << " AHAT streams\n";
    return kOk;
}

/// What the simulated user does (region, tool points), for --connect and --user-inputs alike.
net::SimulatedHeadsetOptions user_options(const SimulateArgs& a) {
    net::SimulatedHeadsetOptions o;
    o.send_roi = !a.no_roi;
    o.send_tool_points = !a.no_tool_points;
    o.tool_points = a.tool_points;
    return o;
}

/// `-o REC --user-inputs FILE`: what `--connect` would send before the frames, in the events
/// file's format, so another client (the C# library's tests) can play the recording to a
/// server exactly as the simulated headset does.
void write_user_inputs(const SimulateArgs& a, const sim::Simulator& simulator, const TriangleMesh& mesh,
                       const CameraModel& camera) {
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const auto inputs = net::simulated_user_inputs(simulator, simulator.render(0), model, camera, user_options(a));
    write_file_atomically(a.user_inputs, [&](std::ostream& os) {
        if (inputs.roi) os << dump_json(nlohmann::json{{"before_frame", 0}, {"event", session::event_to_json(*inputs.roi)}}) << "\n";
        if (inputs.tool_points)
            os << dump_json(nlohmann::json{{"before_frame", 0}, {"event", session::event_to_json(*inputs.tool_points)}}) << "\n";
    });
}

int run_simulate_connect(const SimulateArgs& a, const TriangleMesh& mesh, std::shared_ptr<const CameraModel> camera,
                         const sim::Scenario& scenario) {
    const auto colon = a.connect.rfind(':');
    if (colon == std::string::npos || colon == 0) throw UsageError("--connect takes HOST:PORT, not '" + a.connect + "'");
    net::SimulatedHeadsetOptions o = user_options(a);
    o.host = a.connect.substr(0, colon);
    try {
        o.port = std::stoi(a.connect.substr(colon + 1));
    } catch (const std::exception&) {
        throw UsageError("--connect: '" + a.connect.substr(colon + 1) + "' is not a port");
    }
    o.token = a.token;
    o.repeat = a.repeat;
    o.send_camera = !a.no_camera;
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const sim::Simulator simulator(mesh, *camera, scenario);
    const bool tty = isatty(STDERR_FILENO);
    net::SimulatedSession played;
    try {
        played = net::run_simulated_headset(simulator, model, *camera, o.send_camera ? camera : nullptr, o,
                                             [&](const std::string& m) { if (tty) std::cerr << "\r" << m << "   " << std::flush; });
    } catch (const std::runtime_error& e) {
        if (tty) std::cerr << "\n";
        spdlog::error("{}", e.what());
        return kFailed;
    }
    if (tty) std::cerr << "\n";
    for (const auto& e : played.errors) spdlog::warn("server ERROR {}: {}", net::error_code_name(e.code), e.text);
    for (const auto& s : played.status) {
        const auto j = parse_json_or_discarded(s);
        if (j.is_object() && j.value("event", "") != "status") spdlog::info("server: {}", s);
    }
    const std::string report = dump_json(session::report_to_json(session::score_session(played.frames, played.context)), 2);
    if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& os) { os << report << "\n"; });
    std::cout << report << "\n";
    return kOk;
}

int run_simulate(SimulateArgs a) {
    a.token = resolve_token(a.token_args, false);  // the server judges it
    const LengthUnit unit = a.units == "m" ? LengthUnit::metre : LengthUnit::millimetre;
    const TriangleMesh mesh = load_anatomy_mesh(a.mesh, unit);
    std::shared_ptr<const CameraModel> camera = load_camera_or_default(a.camera);

    sim::Scenario scenario;
    std::string scenario_text = "{}";
    if (!a.scenario.empty()) {
        const auto bytes = read_file_bytes(a.scenario);
        scenario_text.assign(bytes.begin(), bytes.end());
        try {
            scenario = sim::parse_scenario_json(scenario_text, mesh);
        } catch (const std::invalid_argument& e) {
            throw InputError(a.scenario + ": " + e.what());
        }
    } else {
        scenario = sim::make_scenario(mesh);
    }
    if (a.frames > 0) scenario.frames = a.frames;
    if (a.seed >= 0) scenario.seed = static_cast<std::uint64_t>(a.seed);
    if (!a.sensor.empty()) scenario.sensor = sim::sensor_preset(a.sensor);
    if (a.serve_hl2ss >= 0) return run_serve_hl2ss(a, mesh, *camera, scenario);
    if (!a.connect.empty()) return run_simulate_connect(a, mesh, std::move(camera), scenario);
    if (a.output.empty()) throw UsageError("give -o REC.ereg to record, or --connect HOST:PORT to play a server");

    nlohmann::json meta = {{"source", "easyreg simulate"},
                           {"mesh", std::filesystem::path(a.mesh).filename().string()},
                           {"camera", camera->kind()},
                           {"fps", scenario.fps},
                           {"frames", scenario.frames},
                           {"seed", scenario.seed},
                           {"T_rig_camera", pose_to_json(scenario.T_rig_camera)},
                           {"scenario", parse_json(scenario_text, a.scenario.empty() ? "scenario" : a.scenario)},
                           {"sensor", parse_json(sim::sensor_model_json(scenario.sensor), "sensor model")}};
    // Write to a temporary name and rename at the end: a failed run leaves no half recording.
    sim::Simulator simulator(mesh, *camera, scenario);
    write_via_temporary(a.output, [&](const std::filesystem::path& tmp) {
        RecordingWriter writer(tmp, *camera, dump_json(meta));
        const bool tty = isatty(STDERR_FILENO);
        for (int k = 0; k < scenario.frames; ++k) {
            const auto f = simulator.render(k);
            writer.append(f.frame, f.T_camera_model);
            if (tty) std::cerr << "\rsimulating frame " << (k + 1) << "/" << scenario.frames << std::flush;
        }
        if (tty) std::cerr << "\n";
        writer.close();
    });
    if (!a.user_inputs.empty()) write_user_inputs(a, simulator, mesh, *camera);
    std::cout << "wrote " << a.output << ": " << scenario.frames << " frames at " << scenario.fps
              << " Hz (" << scenario.frames / scenario.fps << " s), seed " << scenario.seed
              << ", ground truth T_camera_model in every frame\n";
    return kOk;
}

}  // namespace

void register_simulate(CLI::App& app) {
    auto args = std::make_shared<SimulateArgs>();
    auto* cmd = app.add_subcommand(
        "simulate", "Render a simulated HoloLens 2 AHAT session of a mesh (real unit-ray table, "
                    "sensor model, ground truth) into an .ereg recording");
    cmd->add_option("--model", args->mesh, "anatomy mesh (.stl .ply .obj), model frame")
        ->required()->check(CLI::ExistingFile);
    cmd->add_option("--scenario", args->scenario, "scenario JSON (docs/simulator.md); default: "
                    "static on a table, 500 mm away, 45 Hz")->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", args->output, "output recording .ereg");
    cmd->add_option("--user-inputs", args->user_inputs, "with -o: also write the region and tool points --connect would "
                                                       "send, as an events file (docs/recording.md)");
    cmd->add_option("--connect", args->connect, "HOST:PORT: play the headset to a running `easyreg serve` in real time "
                                                "and report the poses against ground truth");
    add_token_options(*cmd, args->token_args, "with --connect: the server's token");
    cmd->add_option("--json", args->json, "with --connect: write the session report (docs/benchmarks.md keys)");
    cmd->add_option("--repeat", args->repeat, "with --connect: play the rendered frames this many times")
        ->capture_default_str()->check(CLI::Range(1, 100000));
    cmd->add_option("--tool-points", args->tool_points, "with --connect: tool-traced surface points sent for the depth correction")
        ->capture_default_str()->check(CLI::Range(3, 10000));
    cmd->add_flag("--no-roi", args->no_roi, "with --connect: do not send a region of interest");
    cmd->add_flag("--no-tool-points", args->no_tool_points, "with --connect: do not send tool points (no depth correction)");
    cmd->add_flag("--no-camera", args->no_camera, "with --connect: do not send the camera table in HELLO");
    cmd->add_option("--serve-hl2ss", args->serve_hl2ss, "PORT: serve the session as the headset's hl2ss app would (RM Depth "
                                                       "AHAT, lossless; 0: any free port), for serve --hl2ss without a device")
        ->check(CLI::Range(0, 65535));
    cmd->add_option("--max-seconds", args->max_seconds, "with --serve-hl2ss: stop after this long (0: until killed)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--camera", args->camera, "camera model (.npy unit-ray table, .json, .ecam); "
                    "default: the bundled real AHAT table")->check(CLI::ExistingFile);
    cmd->add_option("--units", args->units, "length unit of the mesh")->capture_default_str()
        ->check(CLI::IsMember({"mm", "m"}));
    cmd->add_option("--frames", args->frames, "number of frames (overrides the scenario)")
        ->check(CLI::Range(1, 1000000));
    add_sensor_option(cmd, &args->sensor);
    cmd->add_option("--seed", args->seed, "random seed (overrides the scenario)")
        ->check(CLI::NonNegativeNumber);
    cmd->callback([args] { run_guarded("simulate", [&] { return run_simulate(*args); }); });
}

}  // namespace easyreg::cli
