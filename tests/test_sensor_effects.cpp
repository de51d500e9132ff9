// The realistic sensor terms (docs/simulator.md): each one alone against the classic model on
// the bundled spine in the default scene, so the size each adds is measured, not assumed; and
// each term's own law on a plane (incidence), a moving scene (blur) and a static one (noise).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "easyreg/core/model_prep.hpp"
#include "easyreg/core/raycast.hpp"
#include "easyreg/registration/correction_plausibility.hpp"
#include "easyreg/registration/depth_correction.hpp"
#include "easyreg/sim/scenario_suite.hpp"
#include "easyreg/sim/simulated_headset.hpp"
#include "easyreg/core/stats.hpp"
#include "easyreg/io/mesh_io.hpp"
#include "easyreg/sim/simulator.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

const TriangleMesh& spine() {
    static const TriangleMesh m = [] {
        TriangleMesh mesh = read_mesh(test::bundled_data("spine_lumbar_L1-L5_vhm.ply"));
        orient_outward(mesh);
        return mesh;
    }();
    return m;
}

/// Pixels whose ray meets the anatomy first (by ground truth), and their depths.
struct AnatomyDepths {
    std::vector<std::size_t> pixels;
    std::vector<double> depth_mm;
};

AnatomyDepths anatomy_depths(const TriangleMesh& mesh, const sim::Scenario& sc, int frame) {
    const auto& cam = test::ahat_camera();
    const sim::Simulator simulator(mesh, cam, sc);
    const sim::SimulatedFrame sf = simulator.render(frame);
    const MeshRaycaster rc(mesh);
    const Pose T_model_camera = sf.T_camera_model.inverse();
    AnatomyDepths out;
    for (std::size_t i = 0; i < sf.frame.depth_mm.size(); ++i) {
        const std::uint16_t d = sf.frame.depth_mm[i];
        if (!is_valid_depth(d) || !(cam.pixel_rays()[i].z() > 0)) continue;
        const auto hit = rc.intersect(T_model_camera.translation(), T_model_camera.linear() * cam.pixel_rays()[i].cast<double>());
        if (!hit || hit->t > d + 5) continue;  // the table or an occluder
        out.pixels.push_back(i);
        out.depth_mm.push_back(d);
    }
    return out;
}

/// Per anatomy pixel, what `with` reads minus what `without` reads (pixels both measured).
std::vector<double> added_mm(const sim::Scenario& with, const sim::Scenario& without) {
    const AnatomyDepths a = anatomy_depths(spine(), with, 0), b = anatomy_depths(spine(), without, 0);
    std::vector<double> d;
    std::size_t j = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        while (j < b.pixels.size() && b.pixels[j] < a.pixels[i]) ++j;
        if (j < b.pixels.size() && b.pixels[j] == a.pixels[i]) d.push_back(a.depth_mm[i] - b.depth_mm[j]);
    }
    return d;
}

struct Spread {
    double mean = 0, sd = 0, p05 = 0, p95 = 0;
};
Spread spread(const std::vector<double>& v) {
    Spread s;
    for (double x : v) s.mean += x / v.size();
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / v.size();
    s.sd = std::sqrt(s.sd);
    s.p05 = quantile(v, 0.05);
    s.p95 = quantile(v, 0.95);
    return s;
}

/// The classic model without noise or mixed pixels, skin's bias on: the reference each term
/// is added to.
sim::Scenario reference_scene() {
    sim::Scenario sc = sim::make_scenario(spine());
    sc.anatomy_material = "skin";
    sc.sensor = sim::sensor_preset("ideal");
    sc.sensor.material_bias = true;
    return sc;
}

TEST(SensorEffects, EachRealisticTermAddsItsDocumentedSizeOnTheSpine) {
    const sim::Scenario ref = reference_scene();
    auto with = [&](auto set) {
        sim::Scenario sc = ref;
        set(sc.sensor);
        return spread(added_mm(sc, ref));
    };
    const Spread incidence = with([](auto& s) { s.incidence_bias = true; });
    const Spread variation = with([](auto& s) { s.bias_variation = true; });
    const Spread multipath = with([](auto& s) { s.multipath = true; });
    for (const auto& [name, s] : {std::pair{"incidence", incidence}, {"variation", variation}, {"multipath", multipath}})
        std::printf("%-10s mean %+.2f sd %.2f p05 %+.2f p95 %+.2f mm\n", name, s.mean, s.sd, s.p05, s.p95);
    // Skin reads 6 mm far facing the camera; at the default view most of the spine is tilted
    // 20-60 deg, so the bias grows by 0.3-3 mm, never shrinks.
    EXPECT_GT(incidence.mean, 0.3);
    EXPECT_LT(incidence.mean, 3.0);
    EXPECT_GE(incidence.p05, -0.5);
    // The across-surface field: sd 0.25 x 6 mm = 1.5 mm, centred.
    EXPECT_LT(std::abs(variation.mean), 0.8);
    EXPECT_GT(variation.sd, 0.7);
    EXPECT_LT(variation.sd, 2.3);
    // Multipath only lengthens paths: sides near the drape read up to a few mm far.
    EXPECT_GE(multipath.p05, -0.5);
    EXPECT_GT(multipath.p95, 0.5);
    EXPECT_LT(multipath.p95, 4.0);
}

sim::Scenario facing_square(double tilt_deg) {
    sim::Scenario s;
    s.table.enabled = false;
    s.T_world_model_base.translation() = Vec3(0, 0, 500);
    s.T_world_model_base.linear() = (Eigen::AngleAxisd(M_PI, Vec3::UnitX()) *
                                     Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Vec3::UnitY())).toRotationMatrix();
    s.head_motion = {};
    s.sensor = sim::sensor_preset("ideal");
    s.sensor.material_bias = s.sensor.incidence_bias = true;
    s.anatomy_material = "skin";
    return s;
}

TEST(SensorEffects, IncidenceBiasIsTheMaterialsFacingTheCameraAndGrowsAsTheSurfaceTilts) {
    const auto& cam = test::ahat_camera();
    const TriangleMesh square = test::square_mesh(3000);
    for (const double tilt : {0.0, 45.0, 60.0}) {
        const sim::Scenario sc = facing_square(tilt);
        const sim::Simulator simulator(square, cam, sc);
        const Vec3 ray = cam.pixel_rays()[256 * 512 + 256].cast<double>();
        const double truth = simulator.true_range_mm(0, ray);
        const double b = 6.0, s = sc.sensor.incidence_share;
        // The centre ray is close to the optical axis, so the incidence is about the tilt.
        const double expected = b * ((1 - s) + s / std::cos(tilt * M_PI / 180.0));
        EXPECT_NEAR(simulator.render(0).frame.depth_at(256, 256) - truth, expected, 0.6) << tilt << " deg";
    }
}

TEST(SensorEffects, MotionBlurMixesOnlyWhereTheSceneMovesDuringTheExposure) {
    sim::Scenario sc = sim::make_scenario(spine());
    sc.sensor = sim::sensor_preset("ideal");
    sc.head_motion = {};
    sim::Scenario blurred = sc;
    blurred.sensor.motion_blur = true;
    const auto& cam = test::ahat_camera();
    // Static: bit for bit the same frame.
    EXPECT_EQ(sim::Simulator(spine(), cam, sc).render(3).frame.depth_mm,
              sim::Simulator(spine(), cam, blurred).render(3).frame.depth_mm);
    // Sliding sideways at 500 mm/s: 2 mm during a 4 ms exposure. Pixels on the spine's edges
    // mix the spine and the drape behind it: in-between depths, only near edges.
    sc.anatomy_motion.linear_mm_s = blurred.anatomy_motion.linear_mm_s = Vec3(500, 0, 0);
    const Frame sharp = sim::Simulator(spine(), cam, sc).render(3).frame;
    const Frame smeared = sim::Simulator(spine(), cam, blurred).render(3).frame;
    int changed = 0, changed_by_over_3mm = 0, far_from_edges = 0;
    for (int v = 1; v < 511; ++v)
        for (int u = 1; u < 511; ++u) {
            const int i = v * 512 + u;
            if (!is_valid_depth(sharp.depth_mm[i]) || !is_valid_depth(smeared.depth_mm[i])) continue;
            const int d = std::abs(smeared.depth_mm[i] - sharp.depth_mm[i]);
            if (d == 0) continue;
            ++changed;
            if (d <= 3) continue;
            ++changed_by_over_3mm;
            int step = 0;  // the sharp frame's largest depth step within 2 pixels
            for (int dv = -2; dv <= 2; ++dv)
                for (int du = -2; du <= 2; ++du) {
                    const int j = std::clamp(v + dv, 0, 511) * 512 + std::clamp(u + du, 0, 511);
                    if (is_valid_depth(sharp.depth_mm[j])) step = std::max(step, std::abs(sharp.depth_mm[j] - sharp.depth_mm[i]));
                }
            far_from_edges += step < 10;
        }
    EXPECT_GT(changed_by_over_3mm, 50) << "a moving edge smears";
    EXPECT_LT(far_from_edges, changed_by_over_3mm / 20 + 1) << "large changes only at depth edges";
    EXPECT_GT(changed, changed_by_over_3mm);
}

TEST(SensorEffects, CorrelatedNoiseKeepsAFixedPatternAndASlowShareBetweenFrames) {
    const auto& cam = test::ahat_camera();
    const TriangleMesh square = test::square_mesh(3000);
    sim::Scenario sc = facing_square(0.0);
    sc.sensor.material_bias = false;
    sc.sensor.depth_noise = true;
    sc.sensor.sigma_min_mm = sc.sensor.sigma_ref_mm = 3.0;  // well above the 1 mm rounding
    auto correlation = [&](bool correlated, int a, int b) {
        sim::Scenario s = sc;
        s.sensor.correlated_noise = correlated;
        const sim::Simulator simulator(square, cam, s);
        const Frame fa = simulator.render(a).frame, fb = simulator.render(b).frame;
        double sab = 0, saa = 0, sbb = 0, ma = 0, mb = 0;
        std::vector<std::pair<double, double>> xy;
        for (int v = 156; v < 356; ++v)
            for (int u = 156; u < 356; ++u) xy.emplace_back(fa.depth_at(u, v), fb.depth_at(u, v));
        for (const auto& [x, y] : xy) ma += x / xy.size(), mb += y / xy.size();
        // Subtract each pixel's noise-free range: the plane's range grows off axis.
        for (int v = 156, k = 0; v < 356; ++v)
            for (int u = 156; u < 356; ++u, ++k) {
                const double truth = 500.0 / cam.pixel_rays()[v * 512 + u].z();
                const double x = xy[k].first - truth, y = xy[k].second - truth;
                sab += x * y, saa += x * x, sbb += y * y;
            }
        (void)ma, (void)mb;
        return sab / std::sqrt(saa * sbb);
    };
    const double s = sc.sensor.noise_fixed_share, slow = sc.sensor.noise_slow_share;
    EXPECT_NEAR(correlation(false, 0, 1), 0.0, 0.03) << "white noise";
    EXPECT_NEAR(correlation(true, 0, 1), s + slow, 0.06) << "adjacent frames share the fixed and the slow parts";
    EXPECT_NEAR(correlation(true, 0, 90), s, 0.06) << "two seconds apart only the fixed pattern";
}

/// The along-ray correction fitted from 100 simulated tool points on the first frame.
DepthCorrectionFit fit_from_tool_points(const sim::Scenario& sc) {
    const auto& cam = test::ahat_camera();
    const sim::Simulator simulator(spine(), cam, sc);
    const sim::SimulatedFrame first = simulator.render(0);
    const PointCloud model = prepare_model_from_mesh(spine()).cloud;
    const net::SimulatedUserInputs in = net::simulated_user_inputs(simulator, first, model, cam, {});
    const Pose T_camera_world = sc.T_world_camera(0.0).inverse();
    std::vector<Vec3> tool_camera;
    for (const auto& p : in.tool_points->points_mm) tool_camera.push_back(T_camera_world * p);
    return fit_depth_correction_along_rays(first.frame, cam, tool_camera, {}, {});
}

TEST(SensorEffects, TheCorrectionRecoversTheBiasAtNormalIncidenceAndItsGrowthWithTilt) {
    // Skin: 6 mm facing the camera, growing as 6 · (0.5 + 0.5 / cos θ), i.e. offset 6 mm and
    // incidence term 3 mm; with the depth noise on. Measured tilts come from the noisy surface.
    sim::Scenario sc = reference_scene();
    sc.sensor.incidence_bias = sc.sensor.depth_noise = true;
    const DepthCorrectionFit tilted = fit_from_tool_points(sc);
    std::printf("incidence law: offset %.2f mm, incidence %.2f mm, %d pairs, median %.2f -> %.2f mm\n",
                tilted.correction.range_offset_mm, tilted.correction.incidence_mm, tilted.paired,
                tilted.before.median_mm(), tilted.after.median_mm());
    EXPECT_NEAR(tilted.correction.range_offset_mm, 6.0, 0.8);
    EXPECT_NEAR(tilted.correction.incidence_mm, 3.0, 1.0);
    EXPECT_LT(tilted.after.median_mm(), 1.0);
    // A bias that does not depend on the tilt: no incidence term to speak of.
    sc.sensor.incidence_bias = false;
    const DepthCorrectionFit flat = fit_from_tool_points(sc);
    std::printf("constant bias: offset %.2f mm, incidence %.2f mm\n", flat.correction.range_offset_mm,
                flat.correction.incidence_mm);
    EXPECT_NEAR(flat.correction.range_offset_mm, 6.0, 0.5);
    EXPECT_NEAR(flat.correction.incidence_mm, 0.0, 0.7);
}

TEST(SensorEffects, GrazingPairsNeitherShiftNorRefuseTheCorrection) {
    // The vertebra from 300 mm on the realistic sensor, three draws of the sensor and the
    // user's tool points: the bias is along the rays, so the fitted t stays near zero. Fitted on
    // every pair, the grazing ones (whose window medians under-read the incidence term at their
    // tilt) pulled t 0.4 / 1.1 / 2.2 mm along the rays, and on draw 3 the correction was refused
    // (2.1 mm median residual), leaving tracking 7 mm off.
    const TriangleMesh mesh = read_mesh(test::shared_data("vertebra_L3_vhm.ply"));
    const PointCloud model = prepare_model_from_mesh(mesh).cloud;
    const auto& cam = test::ahat_camera();
    for (int draw = 1; draw <= 3; ++draw) {
        sim::NamedScenario ns = sim::suite_scenario("close", mesh);
        ns.scenario.seed = static_cast<std::uint64_t>(draw);
        const sim::Simulator simulator(mesh, cam, ns.scenario);
        const sim::SimulatedFrame first = simulator.render(0);
        net::SimulatedHeadsetOptions o;
        o.seed = static_cast<std::uint64_t>(6 + draw);
        const net::SimulatedUserInputs in = net::simulated_user_inputs(simulator, first, model, cam, o);
        const Pose T_camera_world = ns.scenario.T_world_camera(0.0).inverse();
        std::vector<Vec3> tool_camera;
        for (const auto& p : in.tool_points->points_mm) tool_camera.push_back(T_camera_world * p);
        const DepthCorrectionFit fit = fit_depth_correction_along_rays(first.frame, cam, tool_camera, {}, {});
        const double t_mm = fit.correction.T_corrected_measured.translation().norm();
        std::printf("draw %d: offset %.2f mm, incidence %.2f mm, |t| %.2f mm, %d pairs, residual median %.2f mm\n",
                    draw, fit.correction.range_offset_mm, fit.correction.incidence_mm, t_mm, fit.paired,
                    fit.after.median_mm());
        EXPECT_LT(t_mm, 0.5) << "draw " << draw;
        const auto why = implausible_correction(fit);
        EXPECT_FALSE(why.has_value()) << "draw " << draw << ": " << why.value_or("");
    }
}

}  // namespace
}  // namespace easyreg
