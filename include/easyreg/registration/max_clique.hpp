#pragma once
// Maximum clique of an undirected graph: exact bitset branch and bound (BBMC: greedy-colouring
// bound, degeneracy ordering) within a node and a time budget, never an unbounded search. When
// a budget runs out the best clique found so far (at least the greedy one) is returned and
// flagged.
#include <cstdint>
#include <vector>

namespace easyreg {

class Graph {
public:
    explicit Graph(int vertices);
    void add_edge(int a, int b);
    [[nodiscard]] bool adjacent(int a, int b) const {
        return (rows_[static_cast<std::size_t>(a) * words_ + (b >> 6)] >> (b & 63)) & 1u;
    }
    [[nodiscard]] int size() const { return n_; }
    [[nodiscard]] int degree(int v) const { return degree_[v]; }
    [[nodiscard]] const std::uint64_t* row(int v) const { return rows_.data() + static_cast<std::size_t>(v) * words_; }
    [[nodiscard]] int words() const { return words_; }
    [[nodiscard]] std::size_t edge_count() const;

private:
    int n_;
    int words_;
    std::vector<std::uint64_t> rows_;  // adjacency bitsets
    std::vector<int> degree_;
};

struct MaxCliqueResult {
    std::vector<int> vertices;  ///< sorted ascending
    bool exact = true;          ///< false when a budget ended the search
};

/// Core number of every vertex (the largest k such that it lies in the graph's k-core).
[[nodiscard]] std::vector<int> core_numbers(const Graph& g);

/// `node_budget` (0: none) also ends the search after that many branch-and-bound nodes: unlike
/// the time budget it gives the same clique whatever else the machine is doing.
[[nodiscard]] MaxCliqueResult max_clique(const Graph& g, double time_budget_ms = 20.0, std::uint64_t node_budget = 0);

}  // namespace easyreg
