#pragma once
// Poses into 3D Slicer (OpenIGTLink protocol v2, packed by Debian's libopenigtlink): a session
// sink that serves every connected OpenIGTLink client (docs/slicer.md for what each message
// becomes in Slicer). Per processed frame a STRING "AnatomyPoseQuality" (state, reason,
// quality), and for TRACKING frames the TRANSFORMs "AnatomyToCamera" and, with a rig pose,
// "AnatomyToWorld" and "CameraToWorld" (the headset's world frame; mm; OpenIGTLink v2 device
// names hold 20 bytes, too few for "AnatomyToHeadsetWorld"); a STATUS "EasyREG" on every
// state change; the model as POLYDATA "AnatomyModel" once per client; the scene cloud as
// POLYDATA "SceneCloud" at a low rate.
//
// OpenIGTLink has no authentication: it listens on loopback unless told otherwise, and it
// never reads a command (what clients send is discarded). Each client has its own bounded
// send queue on one I/O thread: a client that stops reading loses its oldest messages
// (counted); neither it nor a dead one ever holds up tracking or the other clients.
#include <cstdint>
#include <memory>
#include <string>

#include "easyreg/core/types.hpp"
#include "easyreg/session/sink.hpp"

namespace easyreg::igtl {

struct IgtlParams {
    std::string bind = "127.0.0.1";
    int port = 18944;                   ///< Slicer's default; 0: any free port (tests)
    std::size_t max_clients = 16;       ///< more are closed at once
    double scene_hz = 2.0;              ///< SceneCloud rate (0: never)
    int scene_pixel_stride = 4;         ///< SceneCloud: every 4th pixel (~3,000 points)
    std::size_t max_queued_bytes = 8u << 20;  ///< per client, before its oldest messages go
    int socket_send_buffer_bytes = 256 * 1024;  ///< per client: what the kernel may hold too
};

struct IgtlCounts {
    std::uint64_t clients_accepted = 0, clients_refused = 0, clients_closed = 0;
    std::uint64_t messages_queued = 0, messages_dropped = 0;  ///< dropped: a client fell behind
};

class IgtlSink : public session::SessionSink {
public:
    /// Binds and starts serving; throws std::runtime_error naming the address when it cannot.
    /// `model`: the anatomy (model frame, mm) sent to each client as POLYDATA.
    IgtlSink(IgtlParams params, const PointCloud& model);
    ~IgtlSink() override;

    void on_frame(const session::SessionFrame& frame) override;
    void on_status(const session::StatusEvent& status, std::uint64_t connection) override;
    void on_close() override;

    [[nodiscard]] int port() const;
    [[nodiscard]] std::size_t clients() const;
    [[nodiscard]] IgtlCounts counts() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg::igtl
