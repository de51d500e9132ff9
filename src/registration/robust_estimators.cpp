// The 1-D and rotation robust estimators the TLS solver is built from.
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "easyreg/registration/tls_solver.hpp"
#include "easyreg/core/rigid_fit.hpp"

namespace easyreg {

ScalarTlsResult tls_scalar(const std::vector<double>& x, const std::vector<double>& range,
                           const std::vector<double>& weight, double cbar2) {
    // Sweep the interval end points [x_i − r_i·c, x_i + r_i·c]: between two consecutive end
    // points the consensus set is fixed, its TLS optimum is its weighted mean, and the cost is
    // the in-set squared error plus c² for every measurement outside it.
    const std::size_t n = x.size();
    ScalarTlsResult out;
    if (n == 0) return out;
    const double c = std::sqrt(cbar2);
    struct Event {
        double at;
        int i;
        bool enter;
    };
    std::vector<Event> events;
    events.reserve(2 * n);
    double total_w = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double r = std::max(range[i], 1e-12);
        events.push_back({x[i] - r * c, static_cast<int>(i), true});
        events.push_back({x[i] + r * c, static_cast<int>(i), false});
        total_w += weight.empty() ? 1.0 : weight[i];
    }
    std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
        return a.at < b.at || (a.at == b.at && a.enter && !b.enter);
    });
    double sw = 0, swx = 0, swxx = 0, w_in = 0;  // weighted by w_i / r_i²
    double best_cost = std::numeric_limits<double>::infinity();
    double best_x = x[0];
    for (std::size_t e = 0; e < events.size(); ++e) {
        const auto& ev = events[e];
        const double w = weight.empty() ? 1.0 : weight[ev.i];
        const double r2 = std::max(range[ev.i] * range[ev.i], 1e-24);
        const double s = ev.enter ? 1.0 : -1.0;
        sw += s * w / r2;
        swx += s * w * x[ev.i] / r2;
        swxx += s * w * x[ev.i] * x[ev.i] / r2;
        w_in += s * w;
        if (!ev.enter || sw <= 0) continue;
        const double mean = swx / sw;
        const double cost = std::max(0.0, swxx - swx * mean) + cbar2 * (total_w - w_in);
        if (cost < best_cost) {
            best_cost = cost;
            best_x = mean;
        }
    }
    out.value = best_x;
    for (std::size_t i = 0; i < n; ++i)
        if (std::abs(x[i] - best_x) <= range[i] * c) out.inliers.push_back(static_cast<int>(i));
    return out;
}

Eigen::Matrix3d weighted_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                  const std::vector<double>& weight) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < a.size(); ++k) H += (weight.empty() ? 1.0 : weight[k]) * a[k] * b[k].transpose();
    return rotation_from_cross_covariance(H);
}

Eigen::Matrix3d gnc_tls_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                 const std::vector<double>& prior, double bound,
                                 const TlsSolverParams& p, std::vector<double>* final_weights) {
    // Graduated non-convexity for the TLS cost (Yang et al., RA-L 2020): start from the convex
    // surrogate (μ small) and tighten it towards TLS, re-solving a weighted Kabsch each time.
    const std::size_t n = a.size();
    const double bound2 = std::max(bound * bound, 1e-24) * p.cbar2;
    std::vector<double> gnc(n, 1.0), w(n);
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    double mu = 1.0, prev_cost = std::numeric_limits<double>::infinity();
    for (int it = 0; it < p.gnc_max_iterations; ++it) {
        for (std::size_t k = 0; k < n; ++k) w[k] = gnc[k] * (prior.empty() ? 1.0 : prior[k]);
        R = weighted_rotation(a, b, w);
        std::vector<double> r2(n);
        double max_r2 = 0;
        for (std::size_t k = 0; k < n; ++k) max_r2 = std::max(max_r2, r2[k] = (b[k] - R * a[k]).squaredNorm());
        if (it == 0) {
            if (max_r2 <= bound2) break;  // everything is an inlier: least squares is the answer
            mu = 1.0 / (2.0 * max_r2 / bound2 - 1.0);
        }
        const double th1 = (mu + 1.0) / mu * bound2, th2 = mu / (mu + 1.0) * bound2;
        double cost = 0;
        for (std::size_t k = 0; k < n; ++k) {
            cost += (prior.empty() ? 1.0 : prior[k]) * gnc[k] * r2[k];
            if (r2[k] >= th1) gnc[k] = 0.0;
            else if (r2[k] <= th2) gnc[k] = 1.0;
            else gnc[k] = std::sqrt(bound2 * mu * (mu + 1.0) / r2[k]) - mu;
        }
        if (std::abs(cost - prev_cost) < p.gnc_cost_threshold) break;
        prev_cost = cost;
        mu *= p.gnc_factor;
    }
    if (final_weights) *final_weights = gnc;
    return R;
}

}  // namespace easyreg
