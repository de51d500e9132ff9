// The TLS solver (our TEASER++): the peer's six TEASER++ benchmark problems under their own
// tolerances, synthetic outlier sweeps, and refusal when nothing is consistent.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "easyreg/io/mesh_io.hpp"
#include "easyreg/registration/max_clique.hpp"
#include "easyreg/registration/tls_solver.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

std::vector<double> read_numbers(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    for (char& c : text)
        if (c == ',') c = ' ';
    std::istringstream ss(text);
    std::vector<double> v;
    for (double x; ss >> x;) v.push_back(x);
    return v;
}

double param(const std::filesystem::path& p, const std::string& key) {
    std::ifstream in(p);
    for (std::string line; std::getline(in, line);)
        if (line.rfind(key, 0) == 0) return std::stod(line.substr(line.find(':') + 1));
    ADD_FAILURE() << key << " missing in " << p;
    return 0;
}

double geodesic_rad(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
    return rotation_angle_deg(A.transpose() * B) * M_PI / 180.0;
}

class TeaserBenchmark : public ::testing::TestWithParam<int> {};

TEST_P(TeaserBenchmark, PassesThePeersOwnTolerances) {
    const int n = GetParam();
    const auto dir = std::filesystem::path(EASYREG_SHARED_DATA_DIR).parent_path() / "peer-data" /
                     "teaser-benchmark" / ("benchmark_" + std::to_string(n));
    ASSERT_TRUE(std::filesystem::exists(dir)) << dir;
    const auto src = read_point_cloud_ply(dir / "src.ply").points;
    const auto dst = read_point_cloud_ply(dir / "dst.ply").points;
    const auto Rv = read_numbers(dir / "R_ref.csv");
    const auto tv = read_numbers(dir / "t_ref.csv");
    const auto sv = read_numbers(dir / "s_ref.csv");
    ASSERT_EQ(Rv.size(), 9u);
    ASSERT_EQ(tv.size(), 3u);
    Eigen::Matrix3d R_ref;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R_ref(r, c) = Rv[r * 3 + c];
    const Vec3 t_ref(tv[0], tv[1], tv[2]);
    const double s_ref = sv.empty() ? 1.0 : sv[0];

    TlsSolverParams p;
    p.noise_bound_mm = param(dir / "parameters.txt", "Noise Bound");
    p.estimate_scale = true;
    p.min_clique_size = 3;  // the smallest cases have 7 inliers of 10; validity is tested elsewhere
    p.min_inliers = 3;
    const TlsSolution sol = solve_tls(src, dst, {}, p);
    ASSERT_TRUE(sol.valid) << sol.reason;

    const bool noisy = n == 6;
    const double tol_s = noisy ? 1e-2 : 1e-5, tol_r = noisy ? 1e-2 : 1e-5, tol_t = noisy ? 2e-2 : 1e-5;
    EXPECT_LE(std::abs(sol.scale - s_ref), tol_s);
    EXPECT_LE(geodesic_rad(sol.T_dst_src.linear(), R_ref), tol_r);
    EXPECT_LE((sol.T_dst_src.translation() - t_ref).norm(), tol_t);
}

INSTANTIATE_TEST_SUITE_P(PeerData, TeaserBenchmark, ::testing::Values(1, 2, 3, 4, 5, 6));

struct Problem {
    std::vector<Vec3> src, dst;
    Pose T;
    int inliers = 0;
};

// A 200 mm object, N correspondences, a share of them outliers, Gaussian noise sd sigma.
Problem make_problem(int n, double outlier_ratio, double sigma, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> box(-100, 100);
    std::normal_distribution<double> noise(0, sigma);
    Problem pr;
    pr.T = Pose::Identity();
    pr.T.linear() = Eigen::AngleAxisd(box(rng) * 0.0314, Vec3(box(rng), box(rng), box(rng)).normalized()).toRotationMatrix();
    pr.T.translation() = Vec3(box(rng), box(rng), 500 + box(rng));
    const int outliers = static_cast<int>(std::lround(outlier_ratio * n));
    for (int i = 0; i < n; ++i) {
        const Vec3 p(box(rng), box(rng), box(rng));
        pr.src.push_back(p);
        if (i < outliers) pr.dst.push_back(pr.T * Vec3(box(rng), box(rng), box(rng)));
        else pr.dst.push_back(pr.T * p + Vec3(noise(rng), noise(rng), noise(rng)));
    }
    pr.inliers = n - outliers;
    return pr;
}

TEST(TlsSolver, RecoversThePoseUpTo95PercentOutliers) {
    const TlsSolverParams params;
    for (int n : {100, 1000})
        for (double ratio : {0.0, 0.5, 0.8, 0.9, 0.95, 0.99})
            for (std::uint32_t seed = 1; seed <= 3; ++seed) {
                const Problem pr = make_problem(n, ratio, 0.5, seed * 100 + n);
                const TlsSolution sol = solve_tls(pr.src, pr.dst, {}, params);
                const std::string what = std::to_string(n) + " correspondences, " +
                                         std::to_string(ratio * 100) + " % outliers, seed " + std::to_string(seed);
                // Fewer true inliers than the solver needs to trust a clique (100 at 95 %: 5)
                // must be refused; otherwise (1000 at 99 %: 10) it must be solved.
                if (pr.inliers < params.min_clique_size) {
                    EXPECT_FALSE(sol.valid) << what;
                    continue;
                }
                ASSERT_TRUE(sol.valid) << what << ": " << sol.reason;
                EXPECT_LT(rotation_angle_deg(sol.T_dst_src.linear() * pr.T.linear().transpose()), 1.0) << what;
                EXPECT_LT((sol.T_dst_src.translation() - pr.T.translation()).norm(), 1.0) << what;
                EXPECT_GE(static_cast<int>(sol.inliers.size()), pr.inliers * 9 / 10) << what;
            }
}

TEST(TlsSolver, WeightsDecideBetweenTwoConsistentExplanations) {
    // Two equally large groups of correspondences, each consistent with its own pose: the
    // weights are the only thing that tells them apart.
    Problem a = make_problem(60, 0.0, 0.1, 7), b = make_problem(60, 0.0, 0.1, 8);
    std::vector<Vec3> src = a.src, dst = a.dst;
    for (auto& p : b.src) p += Vec3(400, 0, 0);  // keep the groups' lengths mutually inconsistent
    src.insert(src.end(), b.src.begin(), b.src.end());
    dst.insert(dst.end(), b.dst.begin(), b.dst.end());
    std::vector<double> w(120, 1.0);
    for (int i = 60; i < 120; ++i) w[i] = 3.0;
    const auto sol = solve_tls(src, dst, w, TlsSolverParams{});
    ASSERT_TRUE(sol.valid) << sol.reason;
    // The clique is one group; the weights make the rotation and translation follow it.
    EXPECT_TRUE(sol.clique.front() < 60 ? sol.clique.back() < 60 : sol.clique.front() >= 60);
}

TEST(TlsSolver, AllOutliersIsNotAnAnswer) {
    int flagged = 0;
    for (std::uint32_t seed = 1; seed <= 20; ++seed) {
        const Problem pr = make_problem(seed % 2 ? 1000 : 300, 1.0, 0.5, seed);
        const TlsSolution sol = solve_tls(pr.src, pr.dst, {}, TlsSolverParams{});
        flagged += !sol.valid;
        if (sol.valid) ADD_FAILURE() << "seed " << seed << ": all-outlier input accepted, clique " << sol.clique.size();
        else EXPECT_FALSE(sol.reason.empty());
    }
    EXPECT_EQ(flagged, 20);
}

TEST(TlsSolver, CollinearInliersAreRefused) {
    std::vector<Vec3> src, dst;
    for (int i = 0; i < 30; ++i) {
        src.emplace_back(i * 5.0, 0.01 * (i % 3), 0);
        dst.push_back(src.back() + Vec3(10, 20, 30));
    }
    const auto sol = solve_tls(src, dst, {}, TlsSolverParams{});
    EXPECT_FALSE(sol.valid);
    EXPECT_NE(sol.reason.find("collinear"), std::string::npos) << sol.reason;
}

TEST(TlsSolver, CoplanarInliersAreRefused) {
    std::vector<Vec3> src, dst;
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized()).toRotationMatrix();
    for (int i = 0; i < 40; ++i) {
        src.emplace_back(7.0 * (i % 8), 11.0 * (i / 8), 0.0);  // a flat patch
        dst.push_back(T * src.back());
    }
    const auto sol = solve_tls(src, dst, {}, TlsSolverParams{});
    EXPECT_FALSE(sol.valid);
    EXPECT_NE(sol.reason.find("coplanar"), std::string::npos) << sol.reason;
}

TEST(MaxClique, FindsThePlantedCliqueExactly) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    Graph g(300);
    for (int i = 0; i < 300; ++i)
        for (int j = i + 1; j < 300; ++j)
            if (u(rng) < 0.1) g.add_edge(i, j);
    std::vector<int> planted;
    for (int i = 0; i < 300; i += 13) planted.push_back(i);  // 24 vertices
    for (std::size_t a = 0; a < planted.size(); ++a)
        for (std::size_t b = a + 1; b < planted.size(); ++b) g.add_edge(planted[a], planted[b]);
    const auto mc = max_clique(g, 1000.0);
    EXPECT_TRUE(mc.exact);
    EXPECT_EQ(mc.vertices, planted);
    const auto core = core_numbers(g);
    for (int v : planted) EXPECT_GE(core[v], 23);
}

}  // namespace
}  // namespace easyreg
