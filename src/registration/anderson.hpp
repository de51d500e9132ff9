#pragma once
// Anderson acceleration (type II) of a fixed-point map u ← G(u) in R^d, as Zhang et al. use it
// for ICP: the next iterate combines the last m+1 evaluations of G so that the combined
// residual G(u) − u is smallest in the least-squares sense.
#include <Eigen/Core>
#include <deque>

namespace easyreg::detail {

class Anderson {
public:
    explicit Anderson(int window) : window_(window) {}
    void reset() {
        g_.clear();
        f_.clear();
    }
    /// `u`: the current iterate; `g`: G(u). Returns the accelerated next iterate; `extrapolated`
    /// says whether it differs from g (false with no history or a degenerate system).
    Eigen::VectorXd step(const Eigen::VectorXd& u, const Eigen::VectorXd& g, bool& extrapolated);

private:
    int window_;
    std::deque<Eigen::VectorXd> g_, f_;  // G(u_k) and f_k = G(u_k) − u_k, oldest first
};

}  // namespace easyreg::detail
