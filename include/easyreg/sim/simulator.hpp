#pragma once
// Renders what a HoloLens 2 would stream for a scenario: ray-casts the anatomy mesh, the table
// and occluders through the camera's per-pixel rays, then applies the sensor model.
#include <memory>

#include "easyreg/core/camera_model.hpp"
#include "easyreg/core/frame.hpp"
#include "easyreg/core/mesh.hpp"
#include "easyreg/core/raycast.hpp"
#include "easyreg/sim/scenario.hpp"

namespace easyreg::sim {

struct SimulatedFrame {
    Frame frame;              ///< depth + brightness + ticks + T_world_rig, as the headset sends
    Pose T_camera_model;      ///< ground truth
    Pose T_world_model;
    std::size_t anatomy_pixels = 0;           ///< pixels whose ray hits the anatomy first
    std::size_t anatomy_backface_pixels = 0;  ///< ... on the back of its surface (an open mesh seen from behind)
};

class Simulator {
public:
    /// Builds the ray-casting hierarchy once. The mesh is in the model frame, mm.
    Simulator(const TriangleMesh& mesh_model_frame, const CameraModel& camera, Scenario scenario);

    [[nodiscard]] const Scenario& scenario() const { return scenario_; }
    /// Deterministic: the same scenario (seed) gives the same bytes, whatever the thread count.
    [[nodiscard]] SimulatedFrame render(int frame_index) const;

private:
    struct Hit {
        double range_mm = 0.0;   // along the unit ray; 0 = nothing hit
        double cos_incidence = 0.0;
        int material = -1;       // index into materials_
        bool backface = false;   // the anatomy's surface hit from behind
        double extra_bias_mm = 0.0;  // a position-dependent range error (a board's tilt)
    };
    [[nodiscard]] Hit cast(const Vec3& ray_camera, const Pose& T_model_camera,
                           const Pose& T_world_camera, double t_s) const;

    TriangleMesh mesh_;
    MeshRaycaster raycaster_;
    const CameraModel& camera_;
    Scenario scenario_;
    std::vector<Material> materials_;  // 0 anatomy, 1 table, 2.. occluders
};

}  // namespace easyreg::sim
