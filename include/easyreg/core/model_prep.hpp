#pragma once
// Preoperative model preparation: a segmented CT/MRI surface becomes an evenly spread point
// cloud (mm) with outward normals, the form registration and tracking work on.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "easyreg/core/mesh.hpp"
#include "easyreg/core/types.hpp"

namespace easyreg {

enum class LengthUnit { millimetre, metre };

[[nodiscard]] double to_mm_factor(LengthUnit unit);
[[nodiscard]] const char* unit_name(LengthUnit unit);

/// Anatomy a head-mounted depth camera can register is between a few cm (one vertebra) and
/// about 2 m (a whole body). A size outside that is almost always a units mistake.
struct UnitCheck {
    double min_plausible_extent_mm = 10.0;
    double max_plausible_extent_mm = 2500.0;
};

/// nullopt when the largest bounding-box extent, read in `unit`, is a plausible anatomy size;
/// otherwise a message that says what the size would be and which --units to try.
[[nodiscard]] std::optional<std::string> implausible_units_message(const Aabb& box_in_unit,
                                                                   LengthUnit unit,
                                                                   const UnitCheck& check = {});

/// Called now and then during thinning with the points chosen so far and the total, so an
/// app can show progress (the core itself prints nothing).
using SamplingProgress = std::function<void(std::size_t done, std::size_t total)>;

struct SamplingParams {
    int points = 5000;         ///< points in the prepared model
    int oversample = 12;       ///< area-weighted candidates per output point before thinning
    std::uint64_t seed = 1;    ///< the sampling is deterministic for a seed
    SamplingProgress progress; ///< optional
};

struct PreparedModel {
    PointCloud cloud;          ///< model frame, mm, unit outward normals
    double spacing_mm = 0.0;   ///< distance at which thinning stopped: every surface point is
                               ///< within about this of a model point, no two closer than it
    double surface_area_mm2 = 0.0;
    std::size_t faces_flipped = 0;  ///< faces whose winding was corrected to point outward
};

/// Area-weighted sampling over the surface, then farthest-point thinning (a greedy Poisson-disk
/// selection) to exactly `points` evenly spread points. Normals come from the faces after
/// orient_outward. Throws std::invalid_argument for an empty mesh or bad parameters.
[[nodiscard]] PreparedModel prepare_model_from_mesh(TriangleMesh mesh,
                                                    const SamplingParams& params = {});

/// The same thinning for an input that is already a point cloud (PCD). Normals must be present
/// and are kept as given.
[[nodiscard]] PreparedModel prepare_model_from_cloud(const PointCloud& cloud,
                                                     const SamplingParams& params = {});

/// Indices of `count` points chosen by farthest-point sampling, starting at `first`;
/// `final_radius` receives the distance of the last point chosen to the others. About
/// N log(count) time (a kd-tree and a heap); the choices are exactly the all-pairs loop's.
[[nodiscard]] std::vector<std::size_t> farthest_point_sample(const std::vector<Vec3>& points,
                                                             std::size_t count,
                                                             std::size_t first = 0,
                                                             double* final_radius = nullptr,
                                                             const SamplingProgress& progress = {});

}  // namespace easyreg
