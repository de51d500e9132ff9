#pragma once
// Internal: the state behind NearestNeighbors, shared by its k-d tree and its surface grid.
#include <nanoflann.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "easyreg/registration/nearest_neighbors.hpp"

namespace easyreg {

namespace detail {
// Floats halve the tree's memory traffic; at anatomy scale (< 2 m) their 0.1 µm resolution
// is far below any distance we act on. Distances returned are recomputed in double.
struct FloatPoints {
    std::vector<std::array<float, 3>> pts;
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts.size(); }
    [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][d]; }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FloatPoints>, FloatPoints, 3,
                                                   std::uint32_t>;

/// Every cell of a regular grid around the points lists the points that can be nearest to
/// any query inside it; cells beyond the band list none (the tree answers there).
struct SurfaceGrid {
    std::array<float, 3> origin{};
    float inv_cell = 0.0f;
    std::array<int, 3> dims{};
    std::vector<std::uint32_t> start;           // per cell, into cand (size cells + 1)
    std::vector<std::uint32_t> cand;            // candidate point indices
    std::vector<std::array<float, 4>> cand_xyzr; // coordinates and distance to the cell centre,
                                                 // nearest the centre first within each cell
};
}  // namespace detail

struct NearestNeighbors::Impl {
    detail::FloatPoints data;  // the tree keeps a reference: must not move
    std::vector<Vec3> points;  // exact coordinates for the returned distances
    std::unique_ptr<detail::KdTree> tree;
    std::unique_ptr<detail::SurfaceGrid> grid;

    [[nodiscard]] Hit tree_nearest(const Vec3& q) const;
    /// The grid's answer, or index −1 when the query is outside the grid or its band.
    [[nodiscard]] Hit grid_nearest(const Vec3& q) const;
};

}  // namespace easyreg
