#pragma once
// `simulate --serve-hl2ss PORT`: a simulated session served as hl2ss's RM Depth AHAT server
// would on a headset, for tests and the demo without a device: one client at a time; the
// configuration bytes checked the way hl2ss checks them (a bad one closes the connection);
// mode 2 answered with the calibration reply; mode 0/1 streamed as lossless packets at the
// scenario's rate divided by the client's divisor.
#include <atomic>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <filesystem>

#include "easyreg/net/hl2ss_source.hpp"
#include "easyreg/net/socket.hpp"
#include "easyreg/session/session_core.hpp"
#include "easyreg/sim/simulator.hpp"

namespace easyreg::sim {

struct Hl2ssEmulatorOptions {
    std::string bind = "127.0.0.1";
    int port = 3804;  ///< 0: any free port (tests)
    bool realtime = true;
    int repeat = 1;   ///< play the frames this many times per stream
};

class Hl2ssEmulator {
public:
    /// Renders every frame first (the simulator's threads must not compete with the client),
    /// then listens. Throws std::runtime_error when it cannot bind.
    Hl2ssEmulator(const Simulator& simulator, const CameraModel& camera, Hl2ssEmulatorOptions options);
    ~Hl2ssEmulator();
    [[nodiscard]] int port() const;
    /// Serves clients one after another until stop() (or `max_clients` streams have ended).
    void serve(int max_clients = -1);
    void start_in_background(int max_clients = -1);
    void stop();
    [[nodiscard]] int streams_served() const { return streams_; }

private:
    void serve_client(int fd);

    const Simulator& simulator_;
    const CameraModel& camera_;
    Hl2ssEmulatorOptions options_;
    std::vector<Frame> frames_;
    net::detail::Fd listener_;
    std::atomic<bool> stopping_{false};
    std::atomic<int> streams_{0};
    int replays_ = 0;  ///< plays of the frames so far (the clock continues from them)
    std::thread thread_;
};

/// `serve --hl2ss` against `simulate --serve-hl2ss`, in one process: the emulator on a free
/// loopback port, the live hl2ss source (calibration from `calibration_dir`, else fetched and
/// cached there) and `core`, which the caller has built with its sinks — before anything
/// streams, as serve does, or the frames that queue meanwhile would all be dropped. Returns
/// once every packet of one play has arrived and the core has finished.
net::Hl2ssCounts play_through_hl2ss(const Simulator& simulator, const CameraModel& camera, session::SessionCore& core,
                                    int divisor, const std::filesystem::path& calibration_dir,
                                    std::function<void(int, const std::string&)> log = [](int, const std::string&) {});

}  // namespace easyreg::sim
