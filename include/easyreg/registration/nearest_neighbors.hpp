#pragma once
// Exact nearest-neighbour queries over a static 3-D point set (a k-d tree, nanoflann inside
// the .cpp). Built once per cloud and shared read-only: queries are thread-safe.
#include <memory>
#include <vector>

#include "easyreg/core/types.hpp"

namespace easyreg {

class NearestNeighbors {
public:
    struct Hit {
        int index = -1;               ///< into the points given at construction; -1 when empty
        double distance_sq_mm2 = 0.0;
    };

    explicit NearestNeighbors(const std::vector<Vec3>& points);
    ~NearestNeighbors();
    NearestNeighbors(NearestNeighbors&&) noexcept;
    NearestNeighbors& operator=(NearestNeighbors&&) noexcept;

    [[nodiscard]] Hit nearest(const Vec3& query) const;
    /// Up to k nearest, closest first.
    [[nodiscard]] std::vector<Hit> k_nearest(const Vec3& query, int k) const;
    [[nodiscard]] std::size_t size() const;

    /// Precomputes, for every cell of a `cell_mm` grid within `band_mm` of the points, the
    /// points that can be nearest to a query in that cell: nearest() then scans a short list
    /// instead of walking the tree (1.5–2× faster in tracking), with the same nearest point
    /// (up to float ties). For a static cloud queried many times (a tracked model): ~0.1 s and
    /// tens of MB for a 5,000-point spine at 3 mm cells. Throws std::invalid_argument when the
    /// grid would be too large.
    void build_surface_grid(double cell_mm, double band_mm);
    [[nodiscard]] bool has_surface_grid() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg
