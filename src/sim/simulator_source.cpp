#include "easyreg/sim/simulator_source.hpp"

namespace easyreg::sim {

SimulatorSource::SimulatorSource(const Simulator& simulator, const PointCloud& model,
                                 std::shared_ptr<const CameraModel> camera, net::SimulatedHeadsetOptions options,
                                 SimulatorSourcePlan plan)
    : simulator_(simulator), model_(model), camera_(std::move(camera)), options_(std::move(options)), plan_(std::move(plan)) {
    if (plan_.frames.empty())
        for (int k = 0; k < simulator_.scenario().frames; ++k) plan_.frames.push_back(k);
}

session::SourceBatch SimulatorSource::take(std::chrono::milliseconds) {
    session::SourceBatch b;
    if (next_ >= plan_.frames.size()) {
        b.ended = true;
        return b;
    }
    const int index = plan_.frames[next_];
    SimulatedFrame f = simulator_.render(index);
    if (next_ == 0) {
        b.items.emplace_back(session::SourceEvent{
            session::SessionStart{options_.send_camera ? camera_ : nullptr, simulator_.scenario().T_rig_camera, options_.send_camera ? "headset" : "server", ""}, 1});
        const auto inputs = net::simulated_user_inputs(simulator_, f, model_, *camera_, options_);
        if (inputs.roi) b.items.emplace_back(session::SourceEvent{*inputs.roi, 1});
        if (inputs.tool_points) b.items.emplace_back(session::SourceEvent{*inputs.tool_points, 1});
    }
    if (plan_.register_before_each) b.items.emplace_back(session::SourceEvent{net::CommandMessage{net::Command::register_now}, 1});
    session::SourceFrame sf;
    sf.frame = std::move(f.frame);
    sf.frame.sequence = static_cast<std::uint64_t>(index);
    sf.T_camera_model_truth = f.T_camera_model;
    sf.connection = 1;
    b.items.emplace_back(std::move(sf));
    ++next_;
    return b;
}

}  // namespace easyreg::sim
