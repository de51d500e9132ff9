#include "easyreg/registration/nearest_neighbors.hpp"

#include <nanoflann.hpp>

#include <array>

namespace easyreg {
namespace {

// Floats halve the tree's memory traffic; at anatomy scale (< 2 m) their 0.1 µm resolution
// is far below any distance we act on. Distances returned are recomputed in double.
struct FloatPoints {
    std::vector<std::array<float, 3>> pts;
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts.size(); }
    [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][d]; }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const { return false; }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FloatPoints>,
                                                 FloatPoints, 3, std::uint32_t>;
}  // namespace

struct NearestNeighbors::Impl {
    FloatPoints data;            // the tree keeps a reference: must not move
    std::vector<Vec3> points;    // exact coordinates for the returned distances
    std::unique_ptr<Tree> tree;
};

NearestNeighbors::NearestNeighbors(const std::vector<Vec3>& points) : impl_(std::make_unique<Impl>()) {
    impl_->points = points;
    impl_->data.pts.reserve(points.size());
    for (const auto& p : points)
        impl_->data.pts.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    impl_->tree = std::make_unique<Tree>(3, impl_->data, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

NearestNeighbors::~NearestNeighbors() = default;
NearestNeighbors::NearestNeighbors(NearestNeighbors&&) noexcept = default;
NearestNeighbors& NearestNeighbors::operator=(NearestNeighbors&&) noexcept = default;

std::size_t NearestNeighbors::size() const { return impl_->points.size(); }

NearestNeighbors::Hit NearestNeighbors::nearest(const Vec3& q) const {
    Hit hit;
    if (impl_->points.empty()) return hit;
    const float qf[3] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    std::uint32_t idx = 0;
    float d2 = 0;
    if (impl_->tree->knnSearch(qf, 1, &idx, &d2) == 0) return hit;
    hit.index = static_cast<int>(idx);
    hit.distance_sq_mm2 = (impl_->points[idx] - q).squaredNorm();
    return hit;
}

std::vector<NearestNeighbors::Hit> NearestNeighbors::k_nearest(const Vec3& q, int k) const {
    std::vector<Hit> hits;
    if (impl_->points.empty() || k <= 0) return hits;
    const float qf[3] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    std::vector<std::uint32_t> idx(static_cast<std::size_t>(k));
    std::vector<float> d2(static_cast<std::size_t>(k));
    const std::size_t n = impl_->tree->knnSearch(qf, static_cast<std::size_t>(k), idx.data(), d2.data());
    for (std::size_t i = 0; i < n; ++i)
        hits.push_back({static_cast<int>(idx[i]), (impl_->points[idx[i]] - q).squaredNorm()});
    return hits;
}

}  // namespace easyreg
