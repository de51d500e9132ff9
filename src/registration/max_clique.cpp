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

class CliqueSearch {
public:
    CliqueSearch(const Graph& g, double budget_ms, std::uint64_t node_budget)
        : g_(g),
          deadline_(std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<long long>(budget_ms * 1000))),
          node_budget_(node_budget) {}

    std::vector<int> best;
    bool timed_out = false;

    void greedy(const std::vector<int>& core) {
        // From each vertex, grow a clique through its neighbours in decreasing core order.
        std::vector<int> order(g_.size());
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](int a, int b) { return core[a] > core[b]; });
        for (int v : order) {
            if (core[v] + 1 <= static_cast<int>(best.size())) break;
            std::vector<int> clique{v};
            for (int u : order)
                if (u != v && core[u] + 1 > static_cast<int>(best.size()) &&
                    std::all_of(clique.begin(), clique.end(), [&](int c) { return g_.adjacent(u, c); }))
                    clique.push_back(u);
            if (clique.size() > best.size()) best = clique;
        }
    }

    void exact(const std::vector<int>& core) {
        std::vector<int> candidates;
        for (int v = 0; v < g_.size(); ++v)
            if (core[v] + 1 > static_cast<int>(best.size())) candidates.push_back(v);
        std::vector<int> current;
        expand(current, candidates);
    }

private:
    bool out_of_time() {
        ++nodes_;
        if (node_budget_ > 0 && nodes_ >= node_budget_) timed_out = true;
        if ((nodes_ & 255) == 0 && std::chrono::steady_clock::now() > deadline_) timed_out = true;
        return timed_out;
    }

    // Greedy sequential colouring; colour counts bound the clique size (Tomita's MCQ).
    void colour_sort(std::vector<int>& p, std::vector<int>& colours) const {
        std::vector<std::vector<int>> classes;
        for (int v : p) {
            std::size_t c = 0;
            for (; c < classes.size(); ++c)
                if (std::none_of(classes[c].begin(), classes[c].end(), [&](int u) { return g_.adjacent(u, v); }))
                    break;
            if (c == classes.size()) classes.emplace_back();
            classes[c].push_back(v);
        }
        p.clear();
        colours.clear();
        for (std::size_t c = 0; c < classes.size(); ++c)
            for (int v : classes[c]) {
                p.push_back(v);
                colours.push_back(static_cast<int>(c) + 1);
            }
    }

    void expand(std::vector<int>& current, std::vector<int> p) {
        std::vector<int> colours;
        colour_sort(p, colours);
        for (int k = static_cast<int>(p.size()) - 1; k >= 0; --k) {
            if (current.size() + colours[k] <= best.size() || out_of_time()) return;
            const int v = p[k];
            current.push_back(v);
            std::vector<int> next;
            for (int i = 0; i < k; ++i)
                if (g_.adjacent(v, p[i])) next.push_back(p[i]);
            if (next.empty()) {
                if (current.size() > best.size()) best = current;
            } else {
                expand(current, std::move(next));
            }
            current.pop_back();
            if (timed_out) return;
        }
    }

    const Graph& g_;
    std::chrono::steady_clock::time_point deadline_;
    std::uint64_t node_budget_ = 0;
    std::uint64_t nodes_ = 0;
};

}  // namespace

MaxCliqueResult max_clique(const Graph& g, double time_budget_ms, std::uint64_t node_budget) {
    MaxCliqueResult out;
    if (g.size() == 0) return out;
    const auto core = core_numbers(g);
    CliqueSearch search(g, time_budget_ms, node_budget);
    search.greedy(core);
    search.exact(core);
    out.vertices = search.best;
    std::sort(out.vertices.begin(), out.vertices.end());
    out.exact = !search.timed_out;
    return out;
}

}  // namespace easyreg
