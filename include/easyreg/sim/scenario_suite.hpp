#pragma once
// The scenarios every anatomy must pass through the served path (`bench session --meshes`,
// docs/benchmarks.md "Every anatomy"): each built for the mesh at hand, so an occluder covers
// this anatomy and a close view is close to this anatomy.
#include <string>
#include <vector>

#include "easyreg/sim/scenario.hpp"

namespace easyreg::sim {

struct NamedScenario {
    std::string name;
    std::string what;  ///< one line for the table's legend
    Scenario scenario;
};

/// Names of the suite, in order: static, moving, occlusion, distant, close.
[[nodiscard]] std::vector<std::string> suite_scenario_names();

/// The suite's scenario `name` for `mesh` (model frame, mm); std::invalid_argument for an
/// unknown name (listing the known ones).
[[nodiscard]] NamedScenario suite_scenario(const std::string& name, const TriangleMesh& mesh);

}  // namespace easyreg::sim
