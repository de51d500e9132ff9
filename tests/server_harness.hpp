#pragma once
// A server on a free loopback port with its own pipeline and session core, the demo scene's
// data, and the small client helpers the server, viewer and C# client tests share.
#include <gtest/gtest.h>

#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/net/client.hpp"
#include "easyreg/net/server.hpp"
#include "easyreg/session/recording_sink.hpp"
#include "easyreg/session/report.hpp"
#include "easyreg/sim/scenario.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "test_support.hpp"

namespace easyreg::net {

using namespace std::chrono_literals;

struct SharedData {
    TriangleMesh mesh;
    PointCloud model;
    std::shared_ptr<const CameraModel> camera;
    std::vector<Frame> frames;  ///< a few rendered frames of the static demo scene
};

inline const SharedData& shared() {
    static const SharedData d = [] {
        SharedData s;
        s.mesh = read_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
        orient_outward(s.mesh);
        s.model = prepare_model_from_mesh(s.mesh).cloud;
        s.camera = load_camera(test::bundled_data("ahat/ahat_lut_sttar.npy"));
        sim::Scenario sc = sim::make_scenario(s.mesh);
        sc.frames = 4;
        const sim::Simulator simulator(s.mesh, *s.camera, sc);
        for (int k = 0; k < sc.frames; ++k) s.frames.push_back(simulator.render(k).frame);
        return s;
    }();
    return d;
}

inline ServerConfig fast_config() {
    ServerConfig c;
    c.port = 0;
    c.hello_timeout_s = 1.0;
    c.idle_timeout_s = 1.5;
    c.stall_timeout_s = 0.5;
    c.status_interval_s = 0.5;
    return c;
}

/// Every processed frame's full result, as the session core handed it to its sinks.
struct CollectingSink : session::SessionSink {
    void on_frame(const session::SessionFrame& f) override {
        std::lock_guard lock(mutex);
        if (f.result) results.push_back(*f.result);
    }
    std::mutex mutex;
    std::vector<FrameResult> results;
};

/// A server on a free loopback port with its own pipeline and session core (recording to
/// `record` if given, collecting every result).
struct Harness {
    explicit Harness(ServerConfig config = fast_config(), std::filesystem::path record = {})
        : pipeline(shared().model, shared().camera), core(pipeline, {config.status_interval_s}) {
        if (!record.empty()) core.add_sink(std::make_shared<session::RecordingSink>(record), {"recording", 256});
        core.add_sink(collected, {"collect", 1000});
        server = std::make_unique<Server>(config, core);
        server->start();
    }
    ~Harness() { server->stop(); }
    TrackingPipeline pipeline;
    session::SessionCore core;
    std::shared_ptr<CollectingSink> collected = std::make_shared<CollectingSink>();
    std::unique_ptr<Server> server;
};

inline Hello hello(const std::string& token = "") {
    Hello h;
    h.token = token;
    h.device = "test headset";
    h.app = "test_server";
    return h;
}

/// Reads until an ERROR arrives (true if it has `code`) and the server then closes.
inline bool expect_error(Client& c, ErrorCode code, std::chrono::milliseconds within = 3s) {
    const auto deadline = std::chrono::steady_clock::now() + within;
    std::optional<ErrorCode> got;
    try {
        while (std::chrono::steady_clock::now() < deadline) {
            const auto m = c.receive(100ms);
            if (m && std::holds_alternative<ErrorMessage>(*m)) {
                got = std::get<ErrorMessage>(*m).code;
                break;
            }
        }
        if (!got) return false;
        while (std::chrono::steady_clock::now() < deadline) (void)c.receive(100ms);  // until it closes
        ADD_FAILURE() << "the server did not close the connection after ERROR";
    } catch (const std::runtime_error&) {  // connection closed
    }
    if (got != code) ADD_FAILURE() << "got ERROR " << (got ? error_code_name(*got) : "none") << ", expected " << error_code_name(code);
    return got == code;
}

inline nlohmann::json play(Harness& h, const sim::Scenario& sc, SimulatedHeadsetOptions o = {}) {
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    o.port = h.server->port();
    const SimulatedSession s = run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
    for (const auto& e : s.errors) ADD_FAILURE() << "server ERROR " << error_code_name(e.code) << ": " << e.text;
    return session::report_to_json(session::score_session(s.frames, s.context));
}


}  // namespace easyreg::net
