#pragma once
// `easyreg serve`'s TCP server: one headset session at a time on protocol v1 (docs/protocol.md),
// and display-only viewers. It is a frame source of the session core and adds the headset's
// POSE/STATUS sink to it; viewers get every POSE and STATUS of the session through their own
// sink. With `accept_headsets` false (frames from hl2ss or a replay) it serves viewers only
// and is not a frame source.
//
// Two threads: the network thread accepts, reads, decodes, answers PING and queues frames and
// events; the processing thread runs the session core (registration, tracking, every sink).
// The network thread never waits for processing, so frames keep arriving while registration
// runs; the queue is bounded, and of frames that queued up the core processes the newest
// (the others are dropped, counted and still recorded).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "easyreg/session/session_core.hpp"

namespace easyreg::net {

struct ServerConfig {
    std::string bind = "127.0.0.1";  ///< loopback unless told otherwise
    int port = 9100;                 ///< 0: any free port (tests)
    std::string token;               ///< required (non-empty) when `bind` is not loopback
    double hello_timeout_s = 5.0;    ///< a connection must say HELLO within this
    double idle_timeout_s = 10.0;    ///< a session that sends nothing for this long is closed
    double stall_timeout_s = 5.0;    ///< a message begun and not finished for this long
    double send_timeout_s = 2.0;     ///< a headset that stops reading is dropped after this
    std::size_t queue_frames = 64;   ///< frames waiting for processing at most (about 1.4 s)
    double status_interval_s = 1.0;
    bool server_has_camera = true;   ///< else HELLO must carry the headset's camera table
    int camera_width = 512, camera_height = 512;  ///< the server camera's image size (FRAMEs must match)
    std::string server_name = "easyreg " EASYREG_VERSION_STRING;  ///< for WELCOME
    std::string model_name;          ///< for WELCOME
    std::uint32_t model_points = 0;
    /// False when the frames come from another source (`frame_source` names it for the
    /// ERROR a headset gets): then only viewers are accepted.
    bool accept_headsets = true;
    std::string frame_source;
    std::size_t max_viewers = 4;     ///< display-only connections at once
    /// Connections waiting to say HELLO; when full, the oldest silent one makes room.
    std::size_t max_pending = 32;
    /// The server's camera is the bundled table (no --camera): a headset whose HELLO carries
    /// no table would be served with another device's rays, which is warned about.
    bool camera_is_bundled = false;
};

/// nullopt when every value is in its range, else the first one that is not, named as in the
/// config file ("server.send_timeout_s must be 0.05 to 30 s, not -1"). The ranges keep each
/// timeout meaningful: no wait forever, no session dropped at once, every queue bounded.
[[nodiscard]] std::optional<std::string> server_config_problem(const ServerConfig& config);

/// Counts over the server's lifetime (thread-safe snapshot); per-session counts are in STATUS.
struct ServerStats {
    std::uint64_t connections = 0, sessions = 0, rejected_busy = 0, rejected_auth = 0, protocol_errors = 0,
                  timeouts = 0, viewers = 0, superseded = 0;
    std::uint64_t tool_points_superseded = 0;  ///< TOOL_POINTS replaced by a newer set within 0.2 s
    std::uint64_t steering_dropped = 0;        ///< ROI/COMMAND beyond 20 a second
    std::uint64_t frames_received = 0, frames_processed = 0, frames_dropped = 0, frames_overflowed = 0,
                  catch_up_frames = 0;
};

class Server {
public:
    /// Validates the configuration (a token beyond loopback) and binds; throws
    /// std::invalid_argument / std::runtime_error saying what is wrong. Adds the headset sink
    /// to `core`, whose other sinks must be added before start().
    Server(ServerConfig config, session::SessionCore& core);
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    [[nodiscard]] int port() const;  ///< the bound port (useful with port 0)
    /// Starts the network thread (and, when it accepts headsets, the processing thread that
    /// runs the core on it) and returns.
    void start();
    /// Thread-safe and idempotent: closes the session and every viewer with ERROR
    /// shutting_down; when it is the frame source, lets the core pass what is queued to its
    /// sinks (recorded, not processed) and closes them; joins its threads.
    void stop();
    [[nodiscard]] ServerStats stats() const;
    [[nodiscard]] std::size_t viewers_connected() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg::net
