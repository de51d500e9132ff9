#pragma once
// The paper's relative error for the stage experiment: poses recorded at adjacent stage
// positions are paired at random and the motion between them compared with the stage's.
#include <cstdint>
#include <optional>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg::bench {

struct StageErrorStats {
    std::size_t samples = 0;
    std::optional<double> median, q25, q75;  ///< |measured − known|: mm, or deg for rotations
    /// The stricter form: translations compare the displacement vectors (|Δc − Δc_known|, mm),
    /// rotations the whole relative rotation (angle of R_known⁻¹ R_measured, deg).
    std::optional<double> vector_median, vector_q25, vector_q75;
    std::size_t positions_without_pose = 0;  ///< positions where the module gave no pose at all
};

/// `poses[k]`: the T_world_model poses recorded at position k; `known_offset_mm[k]` and
/// `known_rotation_deg[k]` the stage's displacement and rotation (about world z) there.
/// Translations are of `centre_model` (the model's box centre). `samples` pairs in all, drawn
/// over the adjacent positions (k, k+1) that both have poses, from a generator seeded `seed`.
[[nodiscard]] StageErrorStats stage_relative_errors(const std::vector<std::vector<Pose>>& poses,
                                                    const std::vector<Vec3>& known_offset_mm,
                                                    const std::vector<double>& known_rotation_deg,
                                                    bool rotation, const Vec3& centre_model, int samples = 500,
                                                    std::uint64_t seed = 1);

}  // namespace easyreg::bench
