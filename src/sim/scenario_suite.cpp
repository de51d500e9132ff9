#include "easyreg/sim/scenario_suite.hpp"

#include <stdexcept>

namespace easyreg::sim {
namespace {

// Static scenes run 2 s: registration needs well under 1 s and tracking then has 60+ frames.
constexpr int kStaticFrames = 90;

void sway(Motion& m, const Vec3& amplitude_mm, double hz, const Vec3& jitter_deg) {
    m.sway_amplitude_mm = amplitude_mm;
    m.sway_hz = hz;
    m.rotation_jitter_deg = jitter_deg;
}

NamedScenario make_static(const TriangleMesh& mesh) {
    Scenario s = make_scenario(mesh);
    s.frames = kStaticFrames;
    return {"static", "500 mm, 60 deg above the table, the head's natural sway only", s};
}

NamedScenario make_moving(const TriangleMesh& mesh) {
    // data/scenarios/moving.json's motion: 0.25 Hz sway, ~100 mm/s peak, rotation rates near
    // 30 deg/s; one full period.
    Scenario s = make_scenario(mesh);
    s.frames = 180;
    sway(s.anatomy_motion, Vec3(55.6, 29.4, 9.8), 0.25, Vec3(13.4, 7.7, 8.1));
    sway(s.head_motion, Vec3(20, 10, 5), 0.3, Vec3(2, 2, 1));
    return {"moving", "one period of moving.json's sway (100 mm/s, 30 deg/s peaks)", s};
}

NamedScenario make_occlusion(const TriangleMesh& mesh) {
    // A glove held between the camera and the whole anatomy from 2.0 to 3.0 s, a third of the
    // way from the eye, large enough to hide the anatomy's bounding sphere from there.
    Scenario s = make_scenario(mesh);
    s.frames = 180;
    sway(s.anatomy_motion, Vec3(20, 10, 3), 0.25, Vec3(3, 2, 2));
    const Vec3 eye = s.T_world_camera(2.0).translation();
    const Vec3 centre = s.anatomy_pivot_world;
    const double r_anatomy = 0.5 * bounding_box(mesh.vertices).size().norm() + 30.0;  // + the sway
    Occluder o;
    o.center_mm = eye + (centre - eye) / 3.0;
    o.radii_mm = Vec3::Constant(1.2 * r_anatomy / 3.0 + 10.0);
    o.material = "glove";
    o.appear_s = 2.0;
    o.disappear_s = 3.0;
    s.occluders.push_back(o);
    return {"occlusion", "gentle sway, the whole anatomy hidden from 2.0 to 3.0 s", s};
}

NamedScenario make_at_distance(const TriangleMesh& mesh, const std::string& name, double distance_mm) {
    Placement p;
    p.view_distance_mm = distance_mm;
    Scenario s = make_scenario(mesh, p);
    s.frames = kStaticFrames;
    return {name, "static, camera " + std::to_string(static_cast<int>(distance_mm)) + " mm from the anatomy", s};
}

}  // namespace

std::vector<std::string> suite_scenario_names() { return {"static", "moving", "occlusion", "distant", "close"}; }

NamedScenario suite_scenario(const std::string& name, const TriangleMesh& mesh) {
    if (name == "static") return make_static(mesh);
    if (name == "moving") return make_moving(mesh);
    if (name == "occlusion") return make_occlusion(mesh);
    // AHAT's range is usable to ~1 m (phase wrap at 1055 mm); arm's length is 400-600 mm.
    if (name == "distant") return make_at_distance(mesh, name, 800.0);
    if (name == "close") return make_at_distance(mesh, name, 300.0);
    std::string known;
    for (const auto& n : suite_scenario_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown scenario '" + name + "' (known: " + known + ")");
}

}  // namespace easyreg::sim
