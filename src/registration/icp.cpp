#include "easyreg/registration/icp.hpp"
#include "easyreg/core/stats.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "anderson.hpp"
#include "icp_core.hpp"

namespace easyreg {
namespace {

using detail::IcpPair;

double median_abs_residual(const std::vector<IcpPair>& pairs) {
    std::vector<double> r;
    r.reserve(pairs.size());
    for (const auto& pr : pairs) r.push_back(std::abs(pr.r));
    return median(std::move(r));
}

// Anderson works on a 6-vector: the rotation relative to the start (so it stays far from the
// rotation-vector singularity at 180°) and the translation.
Eigen::VectorXd to_u(const Pose& T, const Eigen::Matrix3d& R0) {
    Eigen::VectorXd u(6);
    const Eigen::AngleAxisd aa(T.linear() * R0.transpose());
    u.head<3>() = aa.angle() * aa.axis();
    u.tail<3>() = T.translation();
    return u;
}

Pose from_u(const Eigen::VectorXd& u, const Eigen::Matrix3d& R0) {
    Pose T = Pose::Identity();
    const Vec3 w = u.head<3>();
    const double a = w.norm();
    T.linear() = (a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity()) * R0;
    T.translation() = u.tail<3>();
    return T;
}

/// The most any source point moves going from pose A to pose B (a bound, in mm).
double max_motion(const Pose& A, const Pose& B, const Vec3& centre_src, double radius) {
    const Pose d = B * A.inverse();
    const Vec3 c = A * centre_src;
    return (d * c - c).norm() + Eigen::AngleAxisd(d.linear()).angle() * radius;
}

std::vector<double> pair_weights(const std::vector<IcpPair>& pairs, IcpLoss loss, double nu) {
    std::vector<double> w(pairs.size(), 1.0);
    if (loss == IcpLoss::welsch)
        for (std::size_t k = 0; k < pairs.size(); ++k) w[k] = std::exp(-pairs[k].r * pairs[k].r / (2.0 * nu * nu));
    return w;
}

void check_params(const IcpTarget& target, const IcpParams& p) {
    if (p.loss == IcpLoss::sparse_lp && p.metric != IcpMetric::point_to_point)
        throw std::invalid_argument("sparse ICP is point-to-point only");
    if (p.loss == IcpLoss::sparse_lp && !(p.sparse_p > 0.0 && p.sparse_p < 1.0))
        throw std::invalid_argument("sparse ICP needs 0 < p < 1");
    if (p.max_iterations < 1 || p.anderson_window < 1 || !(p.max_pair_distance_mm > 0.0))
        throw std::invalid_argument("ICP parameters out of range");
    if (p.loss == IcpLoss::welsch &&
        !(std::max(p.nu_floor_spacing_factor * target.spacing_mm(), p.nu_floor_min_mm) > 0.0))
        throw std::invalid_argument("Welsch ICP needs a positive nu floor");
    if (p.loss == IcpLoss::sparse_lp &&
        !(p.sparse_start_threshold_mm > 0.0 && p.sparse_end_threshold_mm > 0.0 && p.sparse_mu_growth >= 1.0))
        throw std::invalid_argument("sparse ICP thresholds must be > 0 and the growth >= 1");
}

}  // namespace

IcpResult icp(const IcpTarget& target, const PointCloud& source, const Pose& T_init, const IcpParams& p) {
    const auto t0 = std::chrono::steady_clock::now();
    check_params(target, p);
    const detail::IcpSource src = detail::select_source(source, p.max_source_points);
    IcpResult out;
    out.T_target_source = T_init;
    if (src.points.empty()) return out;

    Vec3 centre = Vec3::Zero();
    for (const auto& x : src.points) centre += x;
    centre /= static_cast<double>(src.points.size());
    double radius = 0.0;
    for (const auto& x : src.points) radius = std::max(radius, (x - centre).norm());

    Pose T = T_init;
    detail::PairSet set;
    const std::vector<IcpPair>& pairs = set.pairs;
    detail::find_pairs(target, src, T, p, set);
    const double nu_floor = std::max(p.nu_floor_spacing_factor * target.spacing_mm(), p.nu_floor_min_mm);
    double nu = p.loss == IcpLoss::welsch ? std::max(nu_floor, p.nu_start_factor * median_abs_residual(pairs)) : 0.0;
    detail::SparseState sparse;
    if (p.loss == IcpLoss::sparse_lp) {
        sparse.z.assign(src.points.size(), Vec3::Zero());
        sparse.c.assign(src.points.size(), Vec3::Zero());
        sparse.radius_mm = radius;
    }
    const Eigen::Matrix3d R0 = T_init.linear();
    detail::Anderson aa(p.anderson_window);
    double energy = detail::icp_energy(set, p, nu);
    double energy_accepted = energy;
    Pose T_plain = T;           // the last un-accelerated iterate: the fallback
    bool accelerated = false;   // is T an Anderson extrapolation?

    for (int it = 0; it < p.max_iterations; ++it) {
        if (accelerated && energy > energy_accepted) {
            // The energy check (Zhang et al.): an extrapolation that raises the energy is
            // replaced by the plain step it came from, and the history restarts there.
            ++out.anderson_rejected;
            T = T_plain;
            detail::find_pairs(target, src, T, p, set);
            energy = detail::icp_energy(set, p, nu);
            aa.reset();
            accelerated = false;
        }
        energy_accepted = energy;
        if (pairs.size() < 6) break;

        Pose T_next;
        if (p.loss == IcpLoss::sparse_lp)
            T_next = detail::sparse_point_to_point_step(pairs, T, p, sparse);
        else if (p.metric == IcpMetric::point_to_point)
            T_next = detail::point_to_point_step(pairs, pair_weights(pairs, p.loss, nu));
        else
            T_next = detail::point_to_plane_step(pairs, pair_weights(pairs, p.loss, nu), T);
        out.iterations = it + 1;
        T_plain = T_next;

        const bool last_level = p.loss != IcpLoss::welsch || nu <= nu_floor;
        const double tol = last_level ? p.convergence_mm : std::max(p.convergence_mm, p.level_convergence * nu);
        if (max_motion(T, T_next, centre, radius) < tol) {
            T = T_next;
            accelerated = false;
            aa.reset();
            if (p.loss == IcpLoss::welsch && nu > nu_floor) {
                nu = std::max(nu_floor, 0.5 * nu);  // next level of the ν schedule
                detail::find_pairs(target, src, T, p, set);
                energy = energy_accepted = detail::icp_energy(set, p, nu);
                continue;
            }
            out.converged = true;
            break;
        }
        if (p.anderson) {
            T = from_u(aa.step(to_u(T, R0), to_u(T_next, R0), accelerated), R0);
        } else {
            T = T_next;
        }
        detail::find_pairs(target, src, T, p, set);
        energy = detail::icp_energy(set, p, nu);
    }
    if (accelerated && energy > energy_accepted) {
        ++out.anderson_rejected;
        T = T_plain;
        detail::find_pairs(target, src, T, p, set);  // the quality report reads these pairs
    }
    out.T_target_source = T;
    out.nu_mm = nu;
    detail::fill_quality(set, p, out);
    out.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

RefineResult refine(const IcpTarget& model, const PointCloud& scene_camera, const Pose& T_camera_model_init,
                    const IcpParams& params) {
    const IcpResult r = icp(model, scene_camera, T_camera_model_init.inverse(), params);
    RefineResult out;
    out.T_camera_model = r.T_target_source.inverse();
    out.converged = r.converged;
    out.iterations = r.iterations;
    out.rmse_mm = r.rmse_mm;
    out.inlier_fraction = r.inlier_fraction;
    out.time_ms = r.time_ms;
    out.ill_conditioned = r.ill_conditioned;
    out.conditioning = r.conditioning;
    out.slide_sd_mm = r.slide_sd_mm;
    return out;
}

std::vector<IcpMethod> all_icp_methods() {
    return {IcpMethod::point_to_point, IcpMethod::point_to_plane,   IcpMethod::robust_point_to_point,
            IcpMethod::robust_point_to_plane, IcpMethod::fast_icp, IcpMethod::fast_point_to_plane,
            IcpMethod::sparse_icp};
}

std::optional<IcpMethod> icp_method_named(std::string_view name) {
    for (IcpMethod m : all_icp_methods())
        if (method_name(m) == name) return m;
    return std::nullopt;
}

std::string method_name(IcpMethod m) {
    switch (m) {
        case IcpMethod::point_to_point: return "icp_point_to_point";
        case IcpMethod::point_to_plane: return "icp_point_to_plane";
        case IcpMethod::robust_point_to_point: return "robust_point_to_point";
        case IcpMethod::robust_point_to_plane: return "robust_point_to_plane";
        case IcpMethod::fast_icp: return "fast_icp";
        case IcpMethod::fast_point_to_plane: return "fast_point_to_plane";
        case IcpMethod::sparse_icp: return "sparse_icp";
    }
    return "unknown";
}

IcpParams params_for(IcpMethod m) {
    IcpParams p;
    switch (m) {
        case IcpMethod::point_to_point: p.metric = IcpMetric::point_to_point; p.loss = IcpLoss::l2; break;
        case IcpMethod::point_to_plane: p.metric = IcpMetric::point_to_plane; p.loss = IcpLoss::l2; break;
        case IcpMethod::robust_point_to_point:
            p.metric = IcpMetric::point_to_point; p.loss = IcpLoss::welsch; p.anderson = true; break;
        case IcpMethod::robust_point_to_plane: p.metric = IcpMetric::point_to_plane; p.loss = IcpLoss::welsch; break;
        case IcpMethod::fast_icp:
            p.metric = IcpMetric::point_to_point; p.loss = IcpLoss::l2; p.anderson = true; break;
        case IcpMethod::fast_point_to_plane:
            p.metric = IcpMetric::point_to_plane; p.loss = IcpLoss::l2; p.anderson = true; break;
        case IcpMethod::sparse_icp: p.metric = IcpMetric::point_to_point; p.loss = IcpLoss::sparse_lp; break;
    }
    return p;
}

IcpParams refinement_params() {
    IcpParams p = params_for(IcpMethod::robust_point_to_plane);
    p.convergence_mm = 0.01;
    return p;
}

IcpParams tracking_params(IcpMethod m) {
    IcpParams p = params_for(m);
    p.max_pair_distance_mm = 10.0;
    p.max_normal_angle_deg = 60.0;
    // The Welsch kernel's last ν no finer than the sensor's own scatter (AHAT: noise plus a
    // range bias that varies across the surface, a few mm together): below it the kernel
    // keeps only the pairs whose errors happen to be small, a subset chosen by the bias
    // itself, and a long bone's roll or a vertebra's tilt follows that subset
    // (docs/benchmarks.md, "Every anatomy", 2026-12-24).
    p.nu_floor_min_mm = 2.5;
    p.max_iterations = 30;
    p.convergence_mm = 0.01;  // a tenth of the AHAT noise floor's effect on the pose
    p.max_source_points = 2500;  // more adds cost, not accuracy (error ~ σ/√n is far below σ)
    // One thread: on 2 cores a second one gained nothing in the median and, whenever anything
    // else ran (a browser, a slow disk's sink, rendering), made each frame wait for a core at
    // the loop's barrier: p99 8 -> 16 ms with the web view open, 10 ms single-threaded
    // (docs/benchmarks.md, "The web view").
    p.parallel_pairs = false;
    return p;
}

}  // namespace easyreg
