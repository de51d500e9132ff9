// A depth correction from TOOL_POINTS is adopted only when the sensor could be that wrong and
// the tool points fit it: traced off the surface, they once moved tracking 6 → 16.5 mm while
// the RMSE said 0.88 mm. Refused corrections are said in STATUS and flag every POSE.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "easyreg/registration/correction_plausibility.hpp"
#include "easyreg/sim/sensor_model.hpp"
#include "server_harness.hpp"

namespace easyreg::net {
namespace {

DepthCorrectionFit fit_with(double offset_mm, double t_mm, double after_median_mm, int paired = 100) {
    DepthCorrectionFit f;
    f.correction.range_offset_mm = offset_mm;
    f.correction.T_corrected_measured.translation() = Vec3(0, 0, t_mm);
    f.tool_points = 100;
    f.paired = paired;
    f.after.distance_mm.assign(static_cast<std::size_t>(paired), after_median_mm);
    return f;
}

TEST(CorrectionPlausibility, MaterialBiasesPassAndWhatNoSensorDoesIsRefused) {
    EXPECT_FALSE(implausible_correction(fit_with(6.0, 0.3, 0.4)).has_value());   // skin
    EXPECT_FALSE(implausible_correction(fit_with(-2.0, 0.5, 0.6)).has_value());  // bone, reads short
    const auto far = implausible_correction(fit_with(11.8, 0.0, 0.3));
    ASSERT_TRUE(far.has_value());
    EXPECT_NE(far->find("11.8 mm"), std::string::npos) << *far;
    EXPECT_TRUE(implausible_correction(fit_with(6.0, 5.0, 0.3)).has_value());   // offset and t add up
    EXPECT_TRUE(implausible_correction(fit_with(6.0, 0.0, 3.5)).has_value());   // the points fit no surface
    EXPECT_TRUE(implausible_correction(fit_with(6.0, 0.0, 0.3, 30)).has_value());  // most found no surface
    // Judged on the pairs facing the camera where the fit has them: grazing pairs' window
    // medians are the pairing's error, and alone they must not refuse a correction.
    DepthCorrectionFit grazing_far = fit_with(6.0, 0.0, 2.4);
    grazing_far.residual_mm.assign(60, 0.8);
    grazing_far.residual_mm.insert(grazing_far.residual_mm.end(), 20, -1.1);
    EXPECT_FALSE(implausible_correction(grazing_far).has_value());
    DepthCorrectionFit facing_far = fit_with(6.0, 0.0, 0.5);
    facing_far.residual_mm.assign(60, -2.6);
    const auto scattered = implausible_correction(facing_far);
    ASSERT_TRUE(scattered.has_value());
    EXPECT_NE(scattered->find("2.6 mm (median)"), std::string::npos) << *scattered;
    DepthCorrectionFit tilted = fit_with(6.0, 0.0, 0.3);
    tilted.correction.T_corrected_measured.linear() = Eigen::AngleAxisd(0.1, Vec3::UnitX()).toRotationMatrix();
    EXPECT_TRUE(implausible_correction(tilted).has_value());  // 5.7 deg
    CorrectionLimits phantom;  // a 3D-printed phantom reads >10 mm far: the user raises the limit
    phantom.max_offset_mm = 20.0;
    EXPECT_FALSE(implausible_correction(fit_with(11.8, 0.0, 0.3), phantom).has_value());
}

TEST(CorrectionPlausibility, ToolPointsTracedOffTheSurfaceAreRefusedOnTheServedPath) {
    Harness h;
    sim::Scenario sc = sim::make_scenario(shared().mesh);  // skin, 6 mm range bias
    sc.sensor = sim::sensor_preset("classic");
    sc.frames = 45;
    SimulatedHeadsetOptions o;
    o.tool_offset_mm = 6.0;  // the tool held 6 mm above the skin: a 12 mm correction
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    o.port = h.server->port();
    const SimulatedSession s = run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
    bool failed_said = false, tick_says = false;
    for (const auto& text : s.status) {
        const auto j = nlohmann::json::parse(text);
        if (j["event"] == "correction_failed")
            failed_said = j.value("message", "").find("correction refused") != std::string::npos;
        if (j["event"] == "status" && j.contains("correction_refused")) tick_says = true;
    }
    EXPECT_TRUE(failed_said) << [&] {
        std::string all;
        for (const auto& t : s.status) all += t.substr(0, 300) + "\n";
        return all;
    }();
    EXPECT_TRUE(tick_says) << "the 1 Hz STATUS does not say the correction was refused";
    EXPECT_FALSE(h.pipeline.correction().has_value());
    std::lock_guard lock(h.collected->mutex);
    ASSERT_FALSE(h.collected->results.empty());
    for (const auto& r : h.collected->results) EXPECT_TRUE(r.correction_refused) << "frame " << r.frame_sequence;
}

TEST(CorrectionPlausibility, TracedOnTheSurfaceTheCorrectionIsAdopted) {
    Harness h;
    sim::Scenario sc = sim::make_scenario(shared().mesh);
    sc.sensor = sim::sensor_preset("classic");
    sc.frames = 20;
    SimulatedHeadsetOptions o;
    o.port = h.server->port();
    const sim::Simulator simulator(shared().mesh, *shared().camera, sc);
    (void)run_simulated_headset(simulator, shared().model, *shared().camera, shared().camera, o);
    ASSERT_TRUE(h.pipeline.correction().has_value());
    EXPECT_NEAR(h.pipeline.correction()->range_offset_mm, 6.0, 1.0);
    std::lock_guard lock(h.collected->mutex);
    for (const auto& r : h.collected->results) EXPECT_FALSE(r.correction_refused);
}

}  // namespace
}  // namespace easyreg::net
