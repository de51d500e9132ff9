#include "easyreg/registration/nearest_neighbors.hpp"

#include "nearest_neighbors_impl.hpp"

namespace easyreg {

NearestNeighbors::NearestNeighbors(const std::vector<Vec3>& points) : impl_(std::make_unique<Impl>()) {
    impl_->points = points;
    impl_->data.pts.reserve(points.size());
    for (const auto& p : points)
        impl_->data.pts.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    impl_->tree = std::make_unique<detail::KdTree>(3, impl_->data, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

NearestNeighbors::~NearestNeighbors() = default;
NearestNeighbors::NearestNeighbors(NearestNeighbors&&) noexcept = default;
NearestNeighbors& NearestNeighbors::operator=(NearestNeighbors&&) noexcept = default;

std::size_t NearestNeighbors::size() const { return impl_->points.size(); }
bool NearestNeighbors::has_surface_grid() const { return impl_->grid != nullptr; }

NearestNeighbors::Hit NearestNeighbors::Impl::tree_nearest(const Vec3& q) const {
    Hit hit;
    if (points.empty()) return hit;
    const float qf[3] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    std::uint32_t idx = 0;
    float d2 = 0;
    if (tree->knnSearch(qf, 1, &idx, &d2) == 0) return hit;
    hit.index = static_cast<int>(idx);
    hit.distance_sq_mm2 = (points[idx] - q).squaredNorm();
    return hit;
}

NearestNeighbors::Hit NearestNeighbors::nearest(const Vec3& q) const {
    if (impl_->grid) {
        const Hit h = impl_->grid_nearest(q);
        if (h.index >= 0) return h;
    }
    return impl_->tree_nearest(q);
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
