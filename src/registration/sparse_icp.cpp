// Sparse ICP (Bouaziz, Tagliasacchi, Pauly, SGP 2013), point-to-point: min Σ |R x + t − y|^p
// by ADMM, Z carrying the ℓp-shrunk residuals so outliers stop pulling on the rigid fit.
#include <cmath>

#include "icp_core.hpp"

namespace easyreg::detail {
namespace {

/// The ℓp proximal step on one residual vector's length (their `shrink`): 0 below the
/// threshold, else the fixed point of s = 1 − (p/μ) h^(p−2) s^(p−1).
double shrink_scale(double h, double mu, double p) {
    const double ba = std::pow((2.0 / mu) * (1.0 - p), 1.0 / (2.0 - p));
    const double ha = ba + (p / mu) * std::pow(ba, p - 1.0);
    if (h <= ha) return 0.0;
    double s = (ba / h + 1.0) / 2.0;
    for (int i = 0; i < 3; ++i) s = 1.0 - (p / mu) * std::pow(h, p - 2.0) * std::pow(s, p - 1.0);
    return s;
}

/// μ at which the shrinkage threshold is `threshold_mm`: the threshold scales as μ^(−1/(2−p)).
double mu_for_threshold(double threshold_mm, double p) {
    const double ba1 = std::pow(2.0 * (1.0 - p), 1.0 / (2.0 - p));
    const double ha1 = ba1 + p * std::pow(ba1, p - 1.0);
    return std::pow(ha1 / threshold_mm, 2.0 - p);
}

}  // namespace

Pose sparse_point_to_point_step(const std::vector<IcpPair>& pairs, const Pose& T0, const IcpParams& prm,
                                SparseState& st) {
    Pose T = T0;
    double mu = mu_for_threshold(prm.sparse_start_threshold_mm, prm.sparse_p);
    const double mu_max = mu_for_threshold(prm.sparse_end_threshold_mm, prm.sparse_p);
    std::vector<IcpPair> shifted = pairs;  // targets move to q + z − c/μ inside the ADMM
    const std::vector<double> ones(pairs.size(), 1.0);
    for (int outer = 0; outer < prm.sparse_admm_iterations; ++outer) {
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            const int i = pairs[k].source_index;
            const Vec3 x = T * pairs[k].src;
            const Vec3 h = x - pairs[k].q + st.c[i] / mu;
            st.z[i] = shrink_scale(h.norm(), mu, prm.sparse_p) * h;
            shifted[k].q = pairs[k].q + st.z[i] - st.c[i] / mu;
        }
        const Pose T_new = point_to_point_step(shifted, ones);
        double primal = 0.0;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
            const int i = pairs[k].source_index;
            const Vec3 res = T_new * pairs[k].src - pairs[k].q - st.z[i];
            st.c[i] += mu * res;
            primal = std::max(primal, res.norm());
        }
        const double dual = (T_new.translation() - T.translation()).norm() +
                            Eigen::AngleAxisd(T_new.linear() * T.linear().transpose()).angle() * st.radius_mm;
        T = T_new;
        mu = std::min(mu_max, mu * prm.sparse_mu_growth);
        if (primal < prm.convergence_mm && dual < prm.convergence_mm) break;
    }
    return T;
}

}  // namespace easyreg::detail
