#pragma once
// Exact nearest-neighbour queries over a static 3-D point set (a k-d tree, nanoflann inside
// the .cpp). Built once per cloud and shared read-only: queries are thread-safe.
#include <memory>
#include <vector>

#include "easyreg/types.hpp"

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

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace easyreg
