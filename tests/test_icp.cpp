// The ICP family: exact recovery, noisy partial pairs, outliers, Anderson acceleration,
// conditioning, and the model-side refine() used for tracking.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "easyreg/bench/icp_pairs.hpp"
#include "easyreg/core/stats.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/core/model_prep.hpp"
#include "easyreg/registration/icp.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

// Two independent 4,000-point samples of a real vertebra (CT-derived, mm).
struct VertebraSets {
    PointCloud a, b;
};
const VertebraSets& vertebra() {
    static const VertebraSets sets = [] {
        const TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
        SamplingParams sp;
        sp.points = 4000;
        VertebraSets s;
        s.a = prepare_model_from_mesh(mesh, sp).cloud;
        sp.seed = 2;
        s.b = prepare_model_from_mesh(mesh, sp).cloud;
        return s;
    }();
    return sets;
}

Pose test_motion(double deg, const Vec3& axis, const Vec3& t) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    T.translation() = t;
    return T;
}

bench::IcpPair noisy_pair(double overlap, double rotation_deg, double sigma, std::uint64_t seed) {
    bench::IcpPairSpec spec;
    spec.overlap = overlap;
    spec.rotation_deg = rotation_deg;
    spec.noise_sigma_mm = sigma;
    spec.seed = seed;
    return bench::make_icp_pair(vertebra().a, vertebra().b, spec);
}

TEST(NearestNeighbors, AgreesWithBruteForce) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-50, 50);
    std::vector<Vec3> pts(2000);
    for (auto& p : pts) p = Vec3(u(rng), u(rng), u(rng));
    const NearestNeighbors nn(pts);
    for (int q = 0; q < 500; ++q) {
        const Vec3 x(u(rng), u(rng), u(rng));
        double best = 1e300;
        for (const auto& p : pts) best = std::min(best, (p - x).squaredNorm());
        const auto hit = nn.nearest(x);
        ASSERT_GE(hit.index, 0);
        EXPECT_NEAR(hit.distance_sq_mm2, best, 1e-6 * (1 + best));
        const auto k = nn.k_nearest(x, 5);
        ASSERT_EQ(k.size(), 5u);
        for (std::size_t i = 1; i < k.size(); ++i) EXPECT_LE(k[i - 1].distance_sq_mm2, k[i].distance_sq_mm2);
    }
}

TEST(NearestNeighbors, SurfaceGridGivesTheTreesAnswers) {
    // Queries scattered around a real vertebra, inside the band, beyond it and outside the grid.
    const auto& pts = vertebra().a.points;
    NearestNeighbors tree(pts), grid(pts);
    grid.build_surface_grid(1.3, 10.0);
    ASSERT_TRUE(grid.has_surface_grid());
    std::mt19937_64 rng(4);
    std::normal_distribution<double> off(0.0, 6.0);
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    int ties = 0;
    for (int q = 0; q < 20000; ++q) {
        const Vec3 x = pts[pick(rng)] + Vec3(off(rng), off(rng), off(rng)) * (q % 10 == 0 ? 4.0 : 1.0);
        const auto a = tree.nearest(x), b = grid.nearest(x);
        ASSERT_NEAR(a.distance_sq_mm2, b.distance_sq_mm2, 1e-6) << "query " << x.transpose();
        // The same point, unless two lie at the same distance to float precision.
        if (a.index != b.index) ++ties;
    }
    EXPECT_LE(ties, 2);
}

TEST(Icp, EveryMethodRecoversANoiseFreePairExactly) {
    // Source = the target's own points moved by 8 deg and 3 mm: exact correspondences exist.
    const IcpTarget target(vertebra().a);
    const Pose T_true = test_motion(8.0, {1, 2, 3}, {3.0, -1.0, 2.0});
    const PointCloud source = transformed(vertebra().a, T_true.inverse());
    for (IcpMethod m : all_icp_methods()) {
        IcpParams p = params_for(m);
        p.max_iterations = 300;
        p.convergence_mm = 1e-9;
        const IcpResult r = icp(target, source, Pose::Identity(), p);
        const double err = bench::rmse_against_truth(source, r.T_target_source, T_true);
        EXPECT_LT(err, 1e-6) << method_name(m) << " after " << r.iterations << " iterations";
        EXPECT_GT(r.inlier_fraction, 0.99) << method_name(m);
    }
}

double median_of(std::vector<double> v) { return easyreg::median(std::move(v)); }

// Median over 5 random pairs of the RMSE of the source points against the true transform.
double median_error(IcpMethod m, double overlap, double rotation_deg) {
    std::vector<double> e;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const auto pair = noisy_pair(overlap, rotation_deg, 0.33, seed);
        const IcpTarget target(pair.target);
        const IcpResult r = icp(target, pair.source, Pose::Identity(), params_for(m));
        e.push_back(bench::rmse_against_truth(pair.source, r.T_target_source, pair.T_target_source_true));
    }
    return median_of(e);
}

TEST(Icp, NoisyContainedPairsWithinBounds) {
    // σ = 0.33 mm, 10 deg, the source's half of the vertebra all inside the target's (the
    // tracking case: the scene is part of the model). Measured: 0.02-0.04 mm point-to-plane,
    // 0.06-0.11 mm point-to-point, 0.08-0.13 mm sparse.
    for (IcpMethod m : all_icp_methods()) {
        const bool plane = m == IcpMethod::robust_point_to_plane || m == IcpMethod::point_to_plane ||
                           m == IcpMethod::fast_point_to_plane;
        EXPECT_LT(median_error(m, 1.0, 10.0), plane ? 0.06 : 0.16) << method_name(m);
    }
}

TEST(Icp, NoisyPartialPairsWithinBounds) {
    // 60 % overlap: 40 % of the source has no counterpart. Only the robust losses stay near the
    // noise floor (measured 0.06-0.13 mm point-to-plane, 0.15-0.32 mm point-to-point); plain
    // least squares slides towards more overlap (1-3 mm point-to-plane, 5-13 mm point-to-point).
    EXPECT_LT(median_error(IcpMethod::robust_point_to_plane, 0.6, 10.0), 0.15);
    EXPECT_LT(median_error(IcpMethod::robust_point_to_point, 0.6, 10.0), 0.3);
    EXPECT_LT(median_error(IcpMethod::sparse_icp, 0.6, 10.0), 1.0);
    EXPECT_GT(median_error(IcpMethod::point_to_plane, 0.6, 10.0), 0.5);
}

PointCloud with_offset_clutter(const PointCloud& source, double fraction, std::uint64_t seed) {
    // A layer of foreign points 3-8 mm off the surface (a glove, a drape fold): outliers that
    // sit inside every method's pairing distance and pull plain least squares off.
    PointCloud out = source;
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<std::size_t> pick(0, source.size() / 3);
    std::uniform_real_distribution<double> off(3.0, 8.0);
    const auto n_out = static_cast<std::size_t>(fraction / (1.0 - fraction) * source.size());
    for (std::size_t k = 0; k < n_out; ++k) {
        const std::size_t i = pick(rng);  // all on one part of the surface: a biased pull
        out.points.push_back(source.points[i] + off(rng) * source.normals[i]);
        out.normals.push_back(source.normals[i]);
    }
    return out;
}

TEST(Icp, RobustVariantsKeepAccuracyWithThirtyPercentOutliers) {
    const auto pair = noisy_pair(1.0, 10.0, 0.33, 4);
    const IcpTarget target(pair.target);
    const PointCloud cluttered = with_offset_clutter(pair.source, 0.3, 5);
    auto err_of = [&](IcpMethod m) {
        const IcpResult r = icp(target, cluttered, Pose::Identity(), params_for(m));
        return bench::rmse_against_truth(pair.source, r.T_target_source, pair.T_target_source_true);
    };
    const double plain_pt = err_of(IcpMethod::point_to_point), plain_pl = err_of(IcpMethod::point_to_plane);
    const double robust_pt = err_of(IcpMethod::robust_point_to_point);
    const double robust_pl = err_of(IcpMethod::robust_point_to_plane);
    const double sparse = err_of(IcpMethod::sparse_icp);
    // Measured: plain 0.79 / 0.87 mm, robust 0.08 / 0.016 mm, sparse 0.07 mm.
    EXPECT_GT(plain_pt, 0.5);
    EXPECT_GT(plain_pl, 0.5);
    EXPECT_LT(robust_pt, 0.15);
    EXPECT_LT(robust_pl, 0.05);
    EXPECT_LT(sparse, 0.15);
    std::cout << "30 % outliers, RMSE mm: icp " << plain_pt << ", icp-l " << plain_pl << ", robust " << robust_pt
              << ", robust-l " << robust_pl << ", sparse " << sparse << "\n";
}

TEST(Icp, AndersonNeedsFewerIterationsThanPlain) {
    int plain_total = 0, fast_total = 0;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const auto pair = noisy_pair(1.0, 25.0, 0.33, 10 + seed);
        const IcpTarget target(pair.target);
        IcpParams plain = params_for(IcpMethod::point_to_point), fast = params_for(IcpMethod::fast_icp);
        plain.max_iterations = fast.max_iterations = 300;
        const IcpResult rp = icp(target, pair.source, Pose::Identity(), plain);
        const IcpResult rf = icp(target, pair.source, Pose::Identity(), fast);
        const double ep = bench::rmse_against_truth(pair.source, rp.T_target_source, pair.T_target_source_true);
        const double ef = bench::rmse_against_truth(pair.source, rf.T_target_source, pair.T_target_source_true);
        EXPECT_TRUE(rf.converged);
        EXPECT_LT(ef, ep + 0.05) << "seed " << seed;
        plain_total += rp.iterations;
        fast_total += rf.iterations;
    }
    EXPECT_LT(fast_total, 0.85 * plain_total) << "Anderson " << fast_total << " vs plain " << plain_total;
}

TEST(Icp, FlatPatchIsFlaggedIllConditionedAndBoneIsNot) {
    PointCloud plane;
    for (int i = 0; i < 60; ++i)
        for (int j = 0; j < 60; ++j) {
            plane.points.emplace_back(i * 2.0, j * 2.0, 500.0);
            plane.normals.emplace_back(0, 0, 1);
        }
    const IcpTarget flat(plane);
    const PointCloud moved = transformed(plane, test_motion(2.0, {0, 0, 1}, {1.0, 0.5, 0.3}));
    const IcpResult r = icp(flat, moved, Pose::Identity(), params_for(IcpMethod::robust_point_to_plane));
    EXPECT_TRUE(r.ill_conditioned) << "conditioning " << r.conditioning;
    EXPECT_LT(r.conditioning, 1e-6);

    const auto pair = noisy_pair(0.6, 10.0, 0.33, 6);
    const IcpTarget bone(pair.target);
    const IcpResult rb = icp(bone, pair.source, Pose::Identity(), params_for(IcpMethod::robust_point_to_plane));
    EXPECT_FALSE(rb.ill_conditioned) << "conditioning " << rb.conditioning;
}

/// The gate's former measure, for the record of why it refused long bones: the smallest over
/// the largest eigenvalue of the point-to-plane information, rotations scaled by the points'
/// RMS distance from their centroid. Of the camera-facing points, as self_fit sees them.
double spread_scaled_ratio(const PointCloud& cloud) {
    std::vector<std::size_t> seen;
    Vec3 c = Vec3::Zero();
    for (std::size_t i = 0; i < cloud.size(); ++i)
        if (cloud.normals[i].z() < -0.1) {
            seen.push_back(i);
            c += cloud.points[i];
        }
    c /= static_cast<double>(seen.size());
    double r2 = 0;
    for (auto i : seen) r2 += (cloud.points[i] - c).squaredNorm();
    const double L = std::sqrt(r2 / static_cast<double>(seen.size()));
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    for (auto i : seen) {
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = (cloud.points[i] - c).cross(cloud.normals[i]) / L;
        J.tail<3>() = cloud.normals[i];
        H += J * J.transpose();
    }
    const auto ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(H).eigenvalues();
    return ev(0) / ev(5);
}

/// The conditioning of a converged fit of `cloud` against itself (seen from +z, as a camera
/// would: only the points facing it).
IcpResult self_fit(const PointCloud& cloud) {
    PointCloud seen;
    for (std::size_t i = 0; i < cloud.size(); ++i)
        if (cloud.normals[i].z() < -0.1) {
            seen.points.push_back(cloud.points[i]);
            seen.normals.push_back(cloud.normals[i]);
        }
    const IcpTarget target(seen);
    return icp(target, seen, Pose::Identity(), params_for(IcpMethod::robust_point_to_plane));
}

TEST(Icp, CylinderAndSphereCapAreIllConditioned) {
    // A 20 mm radius, 120 mm long cylinder: its axis and its roll are free.
    PointCloud cylinder;
    for (int i = 0; i < 60; ++i)
        for (int k = 0; k < 72; ++k) {
            const double a = k * 2 * M_PI / 72;
            cylinder.points.emplace_back(i * 2.0, 20 * std::cos(a), 500 + 20 * std::sin(a));
            cylinder.normals.emplace_back(0, std::cos(a), std::sin(a));
        }
    const IcpResult c = self_fit(cylinder);
    EXPECT_TRUE(c.ill_conditioned) << "conditioning " << c.conditioning;
    EXPECT_LT(c.conditioning, 1e-6);
    // A 40 mm sphere's camera-facing cap: every rotation about its centre is free.
    PointCloud sphere;
    for (int i = 1; i < 40; ++i)
        for (int k = 0; k < 72; ++k) {
            const double th = i * M_PI / 40, ph = k * 2 * M_PI / 72;
            const Vec3 n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
            sphere.points.push_back(Vec3(0, 0, 500) + 40 * n);
            sphere.normals.push_back(n);
        }
    const IcpResult sp = self_fit(sphere);
    EXPECT_TRUE(sp.ill_conditioned) << "conditioning " << sp.conditioning;
    EXPECT_LT(sp.conditioning, 1e-6);
}

TEST(Icp, ALongBoneIsConditionedByItsOwnRadius) {
    // A 300 mm shaft, bowed by 10 mm, 14 mm in radius at one end and 30 at the other (a
    // straight shaft of one section would slide along its axis), with three 4 mm ridges, a tibia's crests in miniature: its
    // roll is constrained by the ridges. A conditioning that scales rotations by the points'
    // spread (~87 mm here, along the shaft) saw the roll as nearly free and refused the tibia
    // on the served path; the roll must be judged by the shaft's own radius.
    PointCloud shaft;
    auto surface = [](double x, double a) {
        const double r = 14 + 16 * (x / 300) * (x / 300) + 4 * std::cos(3 * a);
        const double bow = 10 * std::sin(M_PI * x / 300);  // a shaft is never straight
        return Vec3(x, bow + r * std::cos(a), 500 + r * std::sin(a));
    };
    for (int i = 0; i < 150; ++i)
        for (int k = 0; k < 120; ++k) {
            const double x = i * 2.0, a = k * 2 * M_PI / 120, h = 1e-4;
            const Vec3 p = surface(x, a);
            Vec3 n = ((surface(x, a + h) - surface(x, a - h)).cross(surface(x + h, a) - surface(x - h, a))).normalized();
            if (n.dot(Vec3(0, std::cos(a), std::sin(a))) < 0) n = -n;  // outward
            shaft.points.push_back(p);
            shaft.normals.push_back(n);
        }
    const IcpResult ridged = self_fit(shaft);
    EXPECT_FALSE(ridged.ill_conditioned) << "conditioning " << ridged.conditioning << ", slide sd " << ridged.slide_sd_mm;
    EXPECT_GT(ridged.conditioning, 1e-4);  // the cylinder's and the sphere's: below 1e-6
    EXPECT_LT(ridged.slide_sd_mm, 0.5);
    // The spread-scaled ratio the gate used before: the roll's information over the largest,
    // with rotations divided by the inliers' RMS radius, far below its 0.02 threshold.
    EXPECT_LT(spread_scaled_ratio(shaft), 0.02);
}

// A thin shell (a 70-degree cap of a 40 mm sphere, its inner wall 1.5 mm in): thin bone in miniature.
PointCloud thin_shell(double spacing_deg) {
    PointCloud c;
    for (double th = 2; th <= 35; th += spacing_deg)
        for (double ph = 0; ph < 360; ph += spacing_deg / std::sin(th * M_PI / 180.0)) {
            const Vec3 n(std::sin(th * M_PI / 180) * std::cos(ph * M_PI / 180),
                         std::sin(th * M_PI / 180) * std::sin(ph * M_PI / 180), std::cos(th * M_PI / 180));
            c.points.push_back(40.0 * n);
            c.normals.push_back(n);
            c.points.push_back(38.5 * n);
            c.normals.push_back(-n);
        }
    return c;
}

TEST(Icp, NormalTestKeepsTheFarWallOfThinAnatomyOut) {
    const PointCloud shell = thin_shell(1.5);
    const IcpTarget target(shell);
    PointCloud outer;  // the wall a camera above sees
    for (std::size_t i = 0; i < shell.size(); i += 2) {
        outer.points.push_back(shell.points[i]);
        outer.normals.push_back(shell.normals[i]);
    }
    // The source starts 1.2 mm inside the wall, 0.3 mm from its far side: most nearest
    // neighbours are on the far side, whose normals point the other way.
    const Pose T_true = test_motion(1.0, {1, 0, 0}, {0.2, 0.1, 1.2});
    const PointCloud source = transformed(outer, T_true.inverse());
    IcpParams with = params_for(IcpMethod::point_to_plane), without = with;
    with.max_normal_angle_deg = 60.0;
    without.max_normal_angle_deg = 180.0;
    const IcpResult rw = icp(target, source, Pose::Identity(), with);
    const IcpResult ro = icp(target, source, Pose::Identity(), without);
    // Without the test the far wall captures the source and the fit looks confident.
    EXPECT_GT(bench::rmse_against_truth(source, ro.T_target_source, T_true), 1.0);
    EXPECT_GT(ro.inlier_fraction, 0.9);
    // With it those pairs never count: the result does not claim the far wall as support.
    EXPECT_LT(rw.inlier_fraction, 0.5) << "error " << bench::rmse_against_truth(source, rw.T_target_source, T_true);
    // From 0.7 mm inside (mostly near-wall neighbours) it converges onto the right wall.
    const Pose T_near = test_motion(1.0, {1, 0, 0}, {0.2, 0.1, 0.7});
    const PointCloud near_source = transformed(outer, T_near.inverse());
    EXPECT_LT(bench::rmse_against_truth(near_source, icp(target, near_source, Pose::Identity(), with).T_target_source, T_near),
              0.05);
}

TEST(Icp, SubsamplingAndTheNuScheduleDoWhatTheySay) {
    const auto pair = noisy_pair(1.0, 10.0, 0.33, 9);
    const IcpTarget target(pair.target);
    IcpParams p = params_for(IcpMethod::robust_point_to_plane);
    const IcpResult all = icp(target, pair.source, Pose::Identity(), p);
    p.max_source_points = 400;
    const IcpResult few = icp(target, pair.source, Pose::Identity(), p);
    EXPECT_LE(few.inliers, 400);
    EXPECT_GT(all.inliers, 1000);
    // ν ends at its floor: max(0.5 × spacing, 0.5 mm).
    EXPECT_NEAR(all.nu_mm, std::max(0.5 * target.spacing_mm(), 0.5), 1e-9);
    EXPECT_LT(bench::rmse_against_truth(pair.source, few.T_target_source, pair.T_target_source_true), 0.15);
}

TEST(Icp, RefineTracksWithTheModelTreeAndReportsQuality) {
    // Tracking form: the tree is on the model; a camera-frame scene patch is brought into it.
    const auto pair = noisy_pair(1.0, 0.0, 0.5, 7);  // source: a noisy half of the vertebra
    const IcpTarget model(vertebra().a);
    const Pose T_camera_model = test_motion(30.0, {0, 1, 0}, {10.0, -20.0, 450.0});
    const PointCloud scene_camera = transformed(pair.source, T_camera_model * pair.T_target_source_true);
    const Pose init = test_motion(3.0, {1, 0, 0}, {1.5, -1.0, 2.0}) * T_camera_model;
    const RefineResult r = refine(model, scene_camera, init, params_for(IcpMethod::fast_point_to_plane));
    EXPECT_LT(rotation_angle_deg(r.T_camera_model.linear() * T_camera_model.linear().transpose()), 0.2);
    EXPECT_LT((r.T_camera_model.translation() - T_camera_model.translation()).norm(), 0.3);
    EXPECT_GT(r.inlier_fraction, 0.95);
    EXPECT_LT(r.rmse_mm, 0.8);  // point-to-plane residual of σ = 0.5 mm noise
    EXPECT_FALSE(r.ill_conditioned);
}

TEST(IcpPairs, OverlapAndScoreFollowTheProtocol) {
    const auto p60 = noisy_pair(0.6, 0.0, 0.0, 8);
    // With no motion and no noise, the share of source points near the target is the overlap
    // (the slab cut is in quantiles of the global set, sampling keeps it approximate).
    const IcpTarget t(p60.target);
    int near = 0;
    for (const auto& x : p60.source.points)
        if (t.neighbors().nearest(p60.T_target_source_true * x).distance_sq_mm2 < 4.0) ++near;
    EXPECT_NEAR(static_cast<double>(near) / p60.source.size(), 0.6, 0.07);
    EXPECT_DOUBLE_EQ(bench::composite_score(1.0, 1.0, 10.0, 10.0, 0.7), 0.0);
    EXPECT_DOUBLE_EQ(bench::composite_score(0.0, 1.0, 0.0, 10.0, 0.7), 100.0);
    EXPECT_DOUBLE_EQ(bench::composite_score(0.5, 1.0, 5.0, 10.0, 0.15), 50.0);
}

}  // namespace
}  // namespace easyreg
