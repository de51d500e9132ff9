// Farthest-point sampling in about N log k time instead of the textbook k·N.
//
// The textbook loop measures every point against every new centre, which made
// `prepare --points 40000` (480,000 candidates) take 23 s and a million points hours. Two
// facts make it near-linear without changing a single choice:
//  * a new centre c can only lower d2[i] (the squared distance of point i to its nearest
//    centre) if |p_i - c|² < d2[i] ≤ R², R² being the current maximum of d2 — so only the
//    points within R of c are visited, found with a kd-tree. R shrinks as centres are added,
//    and the points visited per centre fall to a handful (about N/k);
//  * the maximum of d2 is kept in a max-heap with lazy deletion (an entry is stale once its
//    point's d2 has dropped below it), ordered by d2, then by the lower index.
// The visited points get the same arithmetic as before, and the heap breaks ties as the
// first-index scan did, so the chosen indices are exactly the textbook loop's.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "easyreg/core/model_prep.hpp"

namespace easyreg {
namespace {

/// A static kd-tree over a point set, for "every point within r of c" queries.
class KdTree {
public:
    explicit KdTree(const std::vector<Vec3>& points) : points_(points), order_(points.size()) {
        std::iota(order_.begin(), order_.end(), std::uint32_t{0});
        nodes_.reserve(2 * (points.size() / kLeaf + 1));
        if (!points.empty()) build(0, static_cast<std::uint32_t>(points.size()));
    }

    /// Calls visit(i) for every point i with |p_i - c|² <= r2 (and perhaps a few farther).
    template <typename Visit>
    void within(const Vec3& c, double r2, Visit&& visit) const {
        if (nodes_.empty()) return;
        // Slack so that rounding in the box distance never prunes a point that is inside.
        const double limit = r2 * (1.0 + 1e-9);
        std::uint32_t stack[128];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& n = nodes_[stack[--top]];
            const double box = (n.lo - c).cwiseMax(c - n.hi).cwiseMax(0.0).squaredNorm();
            if (box > limit) continue;
            if (n.left < 0) {
                for (std::uint32_t k = n.begin; k < n.end; ++k) visit(order_[k]);
                continue;
            }
            stack[top++] = static_cast<std::uint32_t>(n.left);
            stack[top++] = static_cast<std::uint32_t>(n.right);
        }
    }

private:
    static constexpr std::uint32_t kLeaf = 24;
    struct Node {
        Vec3 lo, hi;
        std::uint32_t begin = 0, end = 0;
        std::int32_t left = -1, right = -1;
    };

    // Median splits along the widest axis: depth is log2(N / kLeaf) < 64 for any N that fits
    // in memory, so the query stack above cannot overflow.
    std::int32_t build(std::uint32_t begin, std::uint32_t end) {
        const auto id = static_cast<std::int32_t>(nodes_.size());
        nodes_.push_back({});
        Vec3 lo = points_[order_[begin]], hi = lo;
        for (std::uint32_t k = begin + 1; k < end; ++k) {
            lo = lo.cwiseMin(points_[order_[k]]);
            hi = hi.cwiseMax(points_[order_[k]]);
        }
        nodes_[id].lo = lo;
        nodes_[id].hi = hi;
        nodes_[id].begin = begin;
        nodes_[id].end = end;
        if (end - begin <= kLeaf) return id;
        int axis = 0;
        (hi - lo).maxCoeff(&axis);
        const std::uint32_t mid = begin + (end - begin) / 2;
        std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                         [&](std::uint32_t a, std::uint32_t b) { return points_[a][axis] < points_[b][axis]; });
        const std::int32_t left = build(begin, mid);
        const std::int32_t right = build(mid, end);
        nodes_[id].left = left;
        nodes_[id].right = right;
        return id;
    }

    const std::vector<Vec3>& points_;
    std::vector<std::uint32_t> order_;
    std::vector<Node> nodes_;
};

struct Entry {
    double d2;
    std::size_t index;
};
/// Heap order: the larger d2 on top, and among equal d2 the lower index (as the scan chose).
bool heap_less(const Entry& a, const Entry& b) { return a.d2 < b.d2 || (a.d2 == b.d2 && a.index > b.index); }

}  // namespace

std::vector<std::size_t> farthest_point_sample(const std::vector<Vec3>& points, std::size_t count,
                                               std::size_t first, double* final_radius,
                                               const SamplingProgress& progress) {
    std::vector<std::size_t> chosen;
    if (points.empty() || count == 0) return chosen;
    count = std::min(count, points.size());
    chosen.reserve(count);
    const KdTree tree(points);
    std::vector<double> d2(points.size(), std::numeric_limits<double>::infinity());
    std::vector<Entry> heap;
    heap.reserve(2 * points.size());
    std::size_t next = std::min(first, points.size() - 1);
    double radius2 = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < count; ++k) {
        chosen.push_back(next);
        const Vec3 c = points[next];
        auto update = [&](std::size_t i) {
            const double d = (points[i] - c).squaredNorm();
            if (d < d2[i]) {
                d2[i] = d;
                heap.push_back({d, i});
                std::push_heap(heap.begin(), heap.end(), heap_less);
            }
        };
        if (k == 0) {
            for (std::size_t i = 0; i < points.size(); ++i) {
                const double d = (points[i] - c).squaredNorm();
                if (d < d2[i]) d2[i] = d;
                heap.push_back({d2[i], i});
            }
            std::make_heap(heap.begin(), heap.end(), heap_less);
        } else {
            tree.within(c, radius2, update);
        }
        // Drop stale tops; compact when stale entries outnumber the live ones.
        while (heap.front().d2 != d2[heap.front().index]) {
            std::pop_heap(heap.begin(), heap.end(), heap_less);
            heap.pop_back();
        }
        if (heap.size() > 2 * points.size()) {
            std::erase_if(heap, [&](const Entry& e) { return e.d2 != d2[e.index]; });
            std::make_heap(heap.begin(), heap.end(), heap_less);
        }
        radius2 = heap.front().d2;
        next = heap.front().index;
        if (progress && ((k + 1) % 1024 == 0 || k + 1 == count)) progress(k + 1, count);
    }
    if (final_radius) *final_radius = std::sqrt(std::max(radius2, 0.0));
    return chosen;
}

}  // namespace easyreg
