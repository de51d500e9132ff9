#include "anderson.hpp"

#include <Eigen/QR>

namespace easyreg::detail {

Eigen::VectorXd Anderson::step(const Eigen::VectorXd& u, const Eigen::VectorXd& g, bool& extrapolated) {
    extrapolated = false;
    g_.push_back(g);
    f_.push_back(g - u);
    while (static_cast<int>(f_.size()) > window_ + 1) {
        g_.pop_front();
        f_.pop_front();
    }
    const int m = static_cast<int>(f_.size()) - 1;
    if (m == 0) return g;
    // Differences of successive residuals and maps; θ minimises |f_k − ΔF θ|.
    Eigen::MatrixXd dF(g.size(), m), dG(g.size(), m);
    for (int j = 0; j < m; ++j) {
        dF.col(j) = f_[j + 1] - f_[j];
        dG.col(j) = g_[j + 1] - g_[j];
    }
    const Eigen::VectorXd theta = dF.colPivHouseholderQr().solve(f_.back());
    if (!theta.allFinite()) return g;
    extrapolated = true;
    return g - dG * theta;
}

}  // namespace easyreg::detail
