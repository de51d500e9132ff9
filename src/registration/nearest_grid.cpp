// The surface grid: exact nearest neighbours in a few tens of nanoseconds for queries near a
// static surface (tracking brings every frame's points to the same model, ~10^5 queries/s).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nearest_neighbors_impl.hpp"

namespace easyreg {
namespace {

float box_distance(const std::array<float, 3>& p, const std::array<float, 3>& lo, float cell) {
    float d2 = 0.0f;
    for (int a = 0; a < 3; ++a) {
        const float below = lo[a] - p[a], above = p[a] - (lo[a] + cell);
        const float d = std::max({below, above, 0.0f});
        d2 += d * d;
    }
    return std::sqrt(d2);
}

}  // namespace

void NearestNeighbors::build_surface_grid(double cell_mm, double band_mm) {
    if (!(cell_mm > 0.0) || !(band_mm >= 0.0)) throw std::invalid_argument("surface grid: cell and band must be > 0");
    if (impl_->points.empty()) return;
    auto g = std::make_unique<detail::SurfaceGrid>();
    Aabb box = bounding_box(impl_->points);
    const Vec3 lo = box.min - Vec3::Constant(band_mm), hi = box.max + Vec3::Constant(band_mm);
    const Vec3 span = hi - lo;
    double cells_d = 1.0;
    for (int a = 0; a < 3; ++a) cells_d *= std::max(1.0, std::ceil(span[a] / cell_mm));
    if (!(cells_d <= 20'000'000.0))  // also catches NaN spans
        throw std::invalid_argument("surface grid: " + std::to_string(cells_d) + " cells; use a larger cell");
    for (int a = 0; a < 3; ++a) {
        g->origin[a] = static_cast<float>(lo[a]);
        g->dims[a] = std::max(1, static_cast<int>(std::ceil(span[a] / cell_mm)));
    }
    const std::size_t cells = static_cast<std::size_t>(g->dims[0]) * g->dims[1] * g->dims[2];
    g->inv_cell = static_cast<float>(1.0 / cell_mm);
    const auto cell = static_cast<float>(cell_mm);
    const double half_diag = 0.5 * std::sqrt(3.0) * cell_mm;

    // Candidates of a cell: every point that can be nearest to some query in it. With d the
    // centre's nearest distance, any query's nearest lies within d + half-diagonal of the
    // query, so within that distance of the cell box (and d + diagonal of its centre).
    std::vector<std::vector<std::uint32_t>> per_cell(cells);
#pragma omp parallel for schedule(dynamic, 16)
    for (int z = 0; z < g->dims[2]; ++z) {
        std::vector<std::pair<std::uint32_t, float>> found;
        for (int y = 0; y < g->dims[1]; ++y)
            for (int x = 0; x < g->dims[0]; ++x) {
                const std::array<float, 3> c0{g->origin[0] + x * cell, g->origin[1] + y * cell, g->origin[2] + z * cell};
                const Vec3 centre(c0[0] + 0.5 * cell, c0[1] + 0.5 * cell, c0[2] + 0.5 * cell);
                const double d = std::sqrt(impl_->tree_nearest(centre).distance_sq_mm2);
                if (d - half_diag > band_mm) continue;  // no query here is within the band
                const double reach = d + half_diag;
                const float qf[3] = {static_cast<float>(centre.x()), static_cast<float>(centre.y()),
                                     static_cast<float>(centre.z())};
                found.clear();
                const auto r = static_cast<float>(reach + half_diag + 1e-3);
                impl_->tree->radiusSearch(qf, r * r, found, nanoflann::SearchParams(32, 0.0f, false));
                auto& list = per_cell[(static_cast<std::size_t>(z) * g->dims[1] + y) * g->dims[0] + x];
                // Nearest the centre first: a query stops scanning once no later candidate can beat
                // its best (see grid_nearest).
                std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
                for (const auto& [i, d2] : found)
                    if (box_distance(impl_->data.pts[i], c0, cell) <= reach + 1e-3) list.push_back(i);
            }
    }
    g->start.resize(cells + 1);
    std::size_t total = 0;
    for (std::size_t i = 0; i < cells; ++i) {
        g->start[i] = static_cast<std::uint32_t>(total);
        total += per_cell[i].size();
    }
    if (total > std::numeric_limits<std::uint32_t>::max())
        throw std::invalid_argument("surface grid: too many candidates; use a smaller band");
    g->start[cells] = static_cast<std::uint32_t>(total);
    g->cand.reserve(total);
    g->cand_xyzr.reserve(total);
    for (std::size_t c = 0; c < cells; ++c) {
        const int x = static_cast<int>(c % g->dims[0]), y = static_cast<int>((c / g->dims[0]) % g->dims[1]),
                  z = static_cast<int>(c / (static_cast<std::size_t>(g->dims[0]) * g->dims[1]));
        const std::array<float, 3> mid{g->origin[0] + (x + 0.5f) * cell, g->origin[1] + (y + 0.5f) * cell,
                                       g->origin[2] + (z + 0.5f) * cell};
        for (std::uint32_t i : per_cell[c]) {
            const auto& p = impl_->data.pts[i];
            const float r = std::sqrt((p[0] - mid[0]) * (p[0] - mid[0]) + (p[1] - mid[1]) * (p[1] - mid[1]) +
                                      (p[2] - mid[2]) * (p[2] - mid[2]));
            g->cand.push_back(i);
            g->cand_xyzr.push_back({p[0], p[1], p[2], r});
        }
    }
    impl_->grid = std::move(g);
}

NearestNeighbors::Hit NearestNeighbors::Impl::grid_nearest(const Vec3& q) const {
    const auto& g = *grid;
    int ix[3];
    for (int a = 0; a < 3; ++a) {
        const float f = (static_cast<float>(q[a]) - g.origin[a]) * g.inv_cell;
        if (!(f >= 0.0f) || f >= static_cast<float>(g.dims[a])) return {};
        ix[a] = static_cast<int>(f);
    }
    const std::size_t c = (static_cast<std::size_t>(ix[2]) * g.dims[1] + ix[1]) * g.dims[0] + ix[0];
    const std::uint32_t b = g.start[c], e = g.start[c + 1];
    if (b == e) return {};
    const float qx = static_cast<float>(q.x()), qy = static_cast<float>(q.y()), qz = static_cast<float>(q.z());
    const float cell = 1.0f / g.inv_cell;
    const float mx = g.origin[0] + (ix[0] + 0.5f) * cell, my = g.origin[1] + (ix[1] + 0.5f) * cell,
                mz = g.origin[2] + (ix[2] + 0.5f) * cell;
    // |q − p| ≥ |centre − p| − |q − centre|: once that bound passes the best, so does every
    // later candidate (they are sorted by distance to the centre).
    const float off = std::sqrt((qx - mx) * (qx - mx) + (qy - my) * (qy - my) + (qz - mz) * (qz - mz));
    float best = std::numeric_limits<float>::max(), best_d = best;
    std::uint32_t arg = b;
    for (std::uint32_t k = b; k < e; ++k) {
        const auto& p = g.cand_xyzr[k];
        if (p[3] - off > best_d * 1.0001f + 1e-4f) break;
        const float dx = p[0] - qx, dy = p[1] - qy, dz = p[2] - qz;
        const float d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < best) best = d2, arg = k, best_d = std::sqrt(d2);
    }
    const std::uint32_t idx = g.cand[arg];
    return {static_cast<int>(idx), (points[idx] - q).squaredNorm()};
}

}  // namespace easyreg
