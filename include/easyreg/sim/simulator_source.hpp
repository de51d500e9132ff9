#pragma once
// The simulator as a frame source of the session core, with no socket and no real-time
// pacing: a headset session (its camera table and T_rig_camera), the simulated user's region
// and tool points, then the scenario's frames with their ground truth. For tests and
// benchmarks of the served path without a network.
#include <memory>
#include <vector>

#include "easyreg/session/source.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/sim/simulator.hpp"

namespace easyreg::sim {

/// Which of the scenario's frames a SimulatorSource plays, and whether each comes with a
/// "register now" COMMAND before it (the stage experiment's registration module: a fresh
/// registration on every held frame). Empty `frames`: all of them, in order.
struct SimulatorSourcePlan {
    std::vector<int> frames;
    bool register_before_each = false;
};

class SimulatorSource : public session::FrameSource {
public:
    /// Renders lazily, one frame per take(); `camera` is the one the simulator renders with.
    /// The region and tool points come with the first frame played.
    SimulatorSource(const Simulator& simulator, const PointCloud& model, std::shared_ptr<const CameraModel> camera,
                    net::SimulatedHeadsetOptions options = {}, SimulatorSourcePlan plan = {});
    [[nodiscard]] session::SourceBatch take(std::chrono::milliseconds timeout) override;
    [[nodiscard]] bool live() const override { return false; }

private:
    const Simulator& simulator_;
    const PointCloud& model_;
    std::shared_ptr<const CameraModel> camera_;
    net::SimulatedHeadsetOptions options_;
    SimulatorSourcePlan plan_;
    std::size_t next_ = 0;  ///< index into the frames played
};

}  // namespace easyreg::sim
