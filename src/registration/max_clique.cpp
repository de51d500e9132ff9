#include "easyreg/registration/max_clique.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <numeric>

namespace easyreg {

Graph::Graph(int vertices)
    : n_(vertices), words_((vertices + 63) / 64),
      rows_(static_cast<std::size_t>(vertices) * ((vertices + 63) / 64), 0), degree_(vertices, 0) {}

void Graph::add_edge(int a, int b) {
    if (a == b || adjacent(a, b)) return;
    rows_[static_cast<std::size_t>(a) * words_ + (b >> 6)] |= 1ull << (b & 63);
    rows_[static_cast<std::size_t>(b) * words_ + (a >> 6)] |= 1ull << (a & 63);
    ++degree_[a];
    ++degree_[b];
}

std::size_t Graph::edge_count() const {
    std::size_t e = 0;
    for (int d : degree_) e += static_cast<std::size_t>(d);
    return e / 2;
}

std::vector<int> core_numbers(const Graph& g) {
    // Batagelj-Zaversnik bucket peeling, O(V + E).
    const int n = g.size();
    std::vector<int> deg(n), core(n, 0);
    int max_deg = 0;
    for (int v = 0; v < n; ++v) max_deg = std::max(max_deg, deg[v] = g.degree(v));
    std::vector<std::vector<int>> bucket(max_deg + 1);
    for (int v = 0; v < n; ++v) bucket[deg[v]].push_back(v);
    std::vector<char> removed(n, 0);
    int k = 0;
    for (int d = 0; d <= max_deg;) {
        if (bucket[d].empty()) {
            ++d;
            continue;
        }
        const int v = bucket[d].back();
        bucket[d].pop_back();
        if (removed[v] || deg[v] != d) continue;  // stale entry
        k = std::max(k, d);
        core[v] = k;
        removed[v] = 1;
        for (int w = 0; w < g.words(); ++w)
            for (std::uint64_t bits = g.row(v)[w]; bits; bits &= bits - 1) {
                const int u = w * 64 + std::countr_zero(bits);
                if (!removed[u] && deg[u] > 0) {
                    --deg[u];
                    bucket[deg[u]].push_back(u);
                    if (deg[u] < d) d = deg[u];
                }
            }
    }
    return core;
}

namespace {

using Bits = std::vector<std::uint64_t>;

bool any(const Bits& b) {
    return std::any_of(b.begin(), b.end(), [](std::uint64_t w) { return w != 0; });
}

// Bitset branch and bound (San Segundo's BBMC: Tomita's colouring bound computed with word
// operations). Vertices are relabelled so that bit order is the initial order: decreasing
// core number, then degree. The colouring goes in bit order and the branching from the
// highest colour down, so the densest part of the graph is searched first.
class CliqueSearch {
public:
    CliqueSearch(const Graph& g, const std::vector<int>& core, double budget_ms, std::uint64_t node_budget)
        : n_(g.size()), words_((g.size() + 63) / 64), core_(core),
          deadline_(std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<long long>(budget_ms * 1000))),
          node_budget_(node_budget) {
        order_.resize(n_);
        std::iota(order_.begin(), order_.end(), 0);
        std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
            return core[a] != core[b] ? core[a] > core[b] : g.degree(a) > g.degree(b);
        });
        std::vector<int> label(n_);
        for (int i = 0; i < n_; ++i) label[order_[i]] = i;
        adj_.assign(static_cast<std::size_t>(n_) * words_, 0);
        for (int v = 0; v < n_; ++v)
            for (int w = 0; w < g.words(); ++w)
                for (std::uint64_t bits = g.row(v)[w]; bits; bits &= bits - 1) {
                    const int u = label[w * 64 + std::countr_zero(bits)];
                    adj_[static_cast<std::size_t>(label[v]) * words_ + (u >> 6)] |= 1ull << (u & 63);
                }
    }

    std::vector<int> best;  ///< original vertex numbers
    bool timed_out = false;

    void greedy() {
        // From each vertex, grow a clique through its neighbours in decreasing core order.
        for (int i = 0; i < n_; ++i) {
            if (core_[order_[i]] + 1 <= static_cast<int>(best.size())) break;
            std::vector<int> clique{i};
            Bits cand(row(i), row(i) + words_);
            for (int j = 0; j < n_; ++j)
                if (j != i && core_[order_[j]] + 1 > static_cast<int>(best.size()) && test(cand, j)) {
                    clique.push_back(j);
                    for (int w = 0; w < words_; ++w) cand[w] &= row(j)[w];
                }
            if (clique.size() > best.size()) best = to_vertices(clique);
        }
    }

    void exact() {
        Bits p(words_, 0);
        for (int i = 0; i < n_; ++i)
            if (core_[order_[i]] + 1 > static_cast<int>(best.size())) p[i >> 6] |= 1ull << (i & 63);
        std::vector<int> current;
        expand(current, std::move(p));
    }

private:
    [[nodiscard]] const std::uint64_t* row(int v) const { return adj_.data() + static_cast<std::size_t>(v) * words_; }
    static bool test(const Bits& b, int v) { return (b[v >> 6] >> (v & 63)) & 1u; }
    [[nodiscard]] std::vector<int> to_vertices(const std::vector<int>& labels) const {
        std::vector<int> out;
        for (int l : labels) out.push_back(order_[l]);
        return out;
    }

    bool out_of_time() {
        ++nodes_;
        if (node_budget_ > 0 && nodes_ >= node_budget_) timed_out = true;
        if ((nodes_ & 255) == 0 && std::chrono::steady_clock::now() > deadline_) timed_out = true;
        return timed_out;
    }

    // Greedy sequential colouring of `p` in bit order: colour classes are independent sets, so
    // a vertex of colour k heads cliques of at most k within p. Only vertices whose colour can
    // still beat the best clique are listed (the others are never branched on).
    void colour(Bits u, int min_colour, std::vector<int>& vertices, std::vector<int>& colours) const {
        vertices.clear();
        colours.clear();
        for (int k = 1; any(u); ++k) {
            Bits q = u;
            for (int w = 0; w < words_; ++w)
                while (q[w]) {
                    const int v = w * 64 + std::countr_zero(q[w]);
                    q[w] &= q[w] - 1;
                    u[w] &= ~(1ull << (v & 63));
                    for (int x = w; x < words_; ++x) q[x] &= ~row(v)[x];
                    if (k >= min_colour) {
                        vertices.push_back(v);
                        colours.push_back(k);
                    }
                }
        }
    }

    void expand(std::vector<int>& current, Bits p) {
        std::vector<int> vertices, colours;
        colour(p, static_cast<int>(best.size()) - static_cast<int>(current.size()) + 1, vertices, colours);
        for (int k = static_cast<int>(vertices.size()) - 1; k >= 0; --k) {
            if (current.size() + colours[k] <= best.size() || out_of_time()) return;
            const int v = vertices[k];
            current.push_back(v);
            Bits next(words_);
            for (int w = 0; w < words_; ++w) next[w] = p[w] & row(v)[w];
            if (!any(next)) {
                if (current.size() > best.size()) best = to_vertices(current);
            } else {
                expand(current, std::move(next));
            }
            current.pop_back();
            p[v >> 6] &= ~(1ull << (v & 63));
            if (timed_out) return;
        }
    }

    int n_, words_;
    const std::vector<int>& core_;
    std::vector<int> order_;        // label -> vertex
    std::vector<std::uint64_t> adj_;  // relabelled adjacency bitsets
    std::chrono::steady_clock::time_point deadline_;
    std::uint64_t node_budget_ = 0;
    std::uint64_t nodes_ = 0;
};

}  // namespace

MaxCliqueResult max_clique(const Graph& g, double time_budget_ms, std::uint64_t node_budget) {
    MaxCliqueResult out;
    if (g.size() == 0) return out;
    const auto core = core_numbers(g);
    CliqueSearch search(g, core, time_budget_ms, node_budget);
    search.greedy();
    search.exact();
    out.vertices = search.best;
    std::sort(out.vertices.begin(), out.vertices.end());
    out.exact = !search.timed_out;
    return out;
}

}  // namespace easyreg
