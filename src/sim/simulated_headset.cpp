#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/core/ticks.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>
#include "easyreg/io/json_text.hpp"
#include <random>
#include <thread>

#include "easyreg/net/client.hpp"
#include "easyreg/sim/sensor_model.hpp"

namespace easyreg::net {
namespace {

using Clock = std::chrono::steady_clock;

/// Points a tracked tool would trace: camera-facing model points that the first frame shows
/// (a user touches what is in front: nothing nearer on its ray, and the sensor measured
/// a range there), spread at random, with the tool's own error.
std::vector<Vec3> trace_tool_points(const sim::Simulator& simulator, const sim::SimulatedFrame& f, const PointCloud& model,
                                    const CameraModel& camera, const Pose& T_world_camera, const SimulatedHeadsetOptions& o) {
    std::vector<Vec3> visible;
    for (std::size_t i = 0; i < model.size(); ++i) {
        const Vec3 q = f.T_camera_model * model.points[i];
        const Vec3 n = f.T_camera_model.linear() * model.normals[i];
        if (n.dot(-q.normalized()) < 0.3) continue;
        const auto px = camera.project(q);
        if (!px) continue;
        const int u = static_cast<int>(std::lround(px->x())), v = static_cast<int>(std::lround(px->y()));
        if (u < 0 || v < 0 || u >= f.frame.width || v >= f.frame.height) continue;
        const std::uint16_t d = f.frame.depth_at(u, v);
        if (!is_valid_depth(d) || std::abs(simulator.true_range_mm(0, q) - q.norm()) > 2.0) continue;
        visible.push_back(q + o.tool_offset_mm * n);
    }
    std::mt19937_64 rng(o.seed);
    std::shuffle(visible.begin(), visible.end(), rng);
    visible.resize(std::min<std::size_t>(visible.size(), static_cast<std::size_t>(o.tool_points)));
    std::normal_distribution<double> noise(0.0, o.tool_noise_mm);
    for (auto& p : visible) p = T_world_camera * (p + Vec3(noise(rng), noise(rng), noise(rng)));
    return visible;
}

}  // namespace

SimulatedUserInputs simulated_user_inputs(const sim::Simulator& simulator, const sim::SimulatedFrame& first,
                                          const PointCloud& model, const CameraModel& camera,
                                          const SimulatedHeadsetOptions& o) {
    const sim::Scenario& sc = simulator.scenario();
    SimulatedUserInputs out;
    if (o.send_roi) {
        const Pose T_world_camera0 = sc.T_world_camera(0.0);
        const Aabb box = bounding_box(model.points);
        RoiMessage roi;
        roi.frame = RegionFrame::world;
        roi.region = SphereRegion{T_world_camera0 * (first.T_camera_model * box.center()), o.roi_radius_factor * box.size().norm()};
        out.roi = roi;
    }
    if (o.send_tool_points) {
        ToolPointsMessage t;
        t.frame = RegionFrame::world;
        t.points_mm = trace_tool_points(simulator, first, model, camera, sc.T_world_camera(0.0), o);
        out.tool_points = t;
    }
    return out;
}

SimulatedSession run_simulated_headset(const sim::Simulator& simulator, const PointCloud& model, const CameraModel& camera,
                                       std::shared_ptr<const CameraModel> camera_to_send,
                                       const SimulatedHeadsetOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
    const sim::Scenario& sc = simulator.scenario();
    SimulatedSession out;
    out.context.model_centre = bounding_box(model.points).center();

    // Render first: the simulator's threads must not compete with the server while it runs.
    const auto t_render = Clock::now();
    std::vector<sim::SimulatedFrame> rendered;
    rendered.reserve(static_cast<std::size_t>(sc.frames));
    for (int k = 0; k < sc.frames; ++k) {
        rendered.push_back(simulator.render(k));
        if (progress && (k % 10 == 0 || k + 1 == sc.frames))
            progress("rendering frame " + std::to_string(k + 1) + "/" + std::to_string(sc.frames));
    }
    out.render_s = std::chrono::duration<double>(Clock::now() - t_render).count();
    const std::size_t total = rendered.size() * static_cast<std::size_t>(std::max(1, o.repeat));
    out.frames.resize(total);
    for (std::size_t i = 0; i < total; ++i) {
        const auto& r = rendered[i % rendered.size()];
        auto& f = out.frames[i];
        f.sequence = i;
        f.t_s = static_cast<double>(i) / sc.fps;
        f.T_camera_model_truth = r.T_camera_model;
        f.anatomy_pixels = r.anatomy_pixels;
    }

    Client client(o.host, o.port);
    Hello hello;
    hello.token = o.token;
    hello.device = o.device;
    hello.app = "easyreg simulate";
    hello.camera = std::move(camera_to_send);
    hello.T_rig_camera = sc.T_rig_camera;
    say_hello(client, hello);
    const SimulatedUserInputs inputs = simulated_user_inputs(simulator, rendered.front(), model, camera, o);
    if (inputs.roi) client.send(*inputs.roi);
    if (inputs.tool_points) client.send(*inputs.tool_points);

    // Receive on a second thread while the first keeps the sensor's clock.
    std::mutex mutex;
    std::vector<Clock::time_point> sent_at(total);
    std::atomic<bool> done{false};
    const auto t0 = Clock::now();
    std::thread receiver([&] {
        while (!done) {
            std::optional<Message> m;
            try {
                m = client.receive(std::chrono::milliseconds(100));
            } catch (const std::exception&) {
                return;
            }
            if (!m) continue;
            const auto now = Clock::now();
            std::lock_guard lock(mutex);
            if (const auto* p = std::get_if<PoseMessage>(&*m)) {
                if (p->frame_sequence >= total) continue;
                auto& f = out.frames[p->frame_sequence];
                f.answered = true;
                f.state = p->state;
                f.reason = p->reason;
                f.registered = (p->flags & pose_flags::kRegistered) != 0;
                f.pose_valid = (p->flags & pose_flags::kPoseValid) != 0;
                f.catch_up = (p->flags & pose_flags::kCatchUp) != 0;
                f.T_camera_model = p->T_camera_model;
                f.server_latency_ms = p->latency_ms;
                f.round_trip_ms = std::chrono::duration<double, std::milli>(now - sent_at[p->frame_sequence]).count();
                f.answered_s = std::chrono::duration<double>(now - t0).count();
            } else if (const auto* s = std::get_if<StatusMessage>(&*m)) {
                out.status.push_back(s->json);
                const auto j = parse_json_or_discarded(s->json);
                if (j.is_object() && j.contains("event") && j["event"] == "registered" && !out.context.registration_ms &&
                    j.contains("registration_ms") && j["registration_ms"].is_number())
                    out.context.registration_ms = j["registration_ms"].get<double>();
            } else if (const auto* e = std::get_if<ErrorMessage>(&*m)) {
                out.errors.push_back(*e);
            }
        }
    });

    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / sc.fps));
    for (std::size_t i = 0; i < total; ++i) {
        if (o.realtime) std::this_thread::sleep_until(t0 + period * static_cast<long>(i));
        FrameMessage fm{rendered[i % rendered.size()].frame};
        fm.frame.sequence = i;
        fm.frame.host_ticks = sc.start_ticks + seconds_to_ticks(out.frames[i].t_s);
        {
            std::lock_guard lock(mutex);
            sent_at[i] = Clock::now();
        }
        if (!client.send(fm)) break;
        if (progress && i % 45 == 0) progress("sent frame " + std::to_string(i + 1) + "/" + std::to_string(total));
    }
    // Wait for the last answers (the server may still be catching up).
    const auto linger_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.linger_s));
    while (Clock::now() < linger_end) {
        {
            std::lock_guard lock(mutex);
            if (out.frames.back().answered) break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    done = true;
    receiver.join();
    client.close();
    return out;
}

}  // namespace easyreg::net
