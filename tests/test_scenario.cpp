// Scenario JSON: the keys docs/simulator.md promises, and refusals that name the key.
#include <gtest/gtest.h>

#include "easyreg/sim/scenario.hpp"
#include "test_support.hpp"

namespace easyreg {
namespace {

std::string error_of(const std::string& json) {
    try {
        (void)sim::parse_scenario_json(json, test::square_mesh(50));
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "";
}

TEST(ScenarioJson, PathWithSpeedsGetsItsTimesFromDistance) {
    const auto s = sim::parse_scenario_json(R"({
      "fps": 5, "frames": 10, "seed": 9,
      "anatomy": {"material": "pla", "motion": {"path": [
         {"offset_mm": [0, 0, 0]},
         {"speed_mm_s": 50, "offset_mm": [100, 0, 0]},
         {"angular_speed_deg_s": 30, "offset_mm": [100, 0, 0], "rotation_deg": [0, 0, 90]}]}},
      "view": {"distance_mm": 600, "elevation_deg": 45},
      "table": {"height_mm": -20, "material": "steel"}
    })", test::square_mesh(50));
    EXPECT_EQ(s.fps, 5.0);
    EXPECT_EQ(s.frames, 10);
    EXPECT_EQ(s.seed, 9u);
    EXPECT_EQ(s.anatomy_material, "pla");
    ASSERT_EQ(s.anatomy_motion.path.size(), 3u);
    EXPECT_DOUBLE_EQ(s.anatomy_motion.path[1].t_s, 2.0);  // 100 mm at 50 mm/s
    EXPECT_DOUBLE_EQ(s.anatomy_motion.path[2].t_s, 5.0);  // then 90 deg at 30 deg/s
    // Halfway along the first segment the anatomy has moved 50 mm in world x.
    const Vec3 p0 = s.T_world_model(0).translation(), p1 = s.T_world_model(1.0).translation();
    EXPECT_NEAR((p1 - p0).x(), 50.0, 1e-9);
    EXPECT_NEAR(rotation_angle_deg(s.T_world_model(3.5).linear() * s.T_world_model(2.0).linear().transpose()), 45.0, 1e-6);
    // On the table: the 50 mm square lies flat, 600 mm from the camera.
    EXPECT_NEAR(s.anatomy_pivot_world.z(), -20.0, 1e-9);
    EXPECT_NEAR((s.T_world_camera(0).translation() - s.anatomy_pivot_world).norm(), 600.0, 1e-9);
}

TEST(ScenarioJson, RefusesTyposAndNonsenseByName) {
    EXPECT_NE(error_of(R"({"fsp": 45})").find("'fsp'"), std::string::npos);
    EXPECT_NE(error_of(R"({"anatomy": {"material": "wood"}})").find("wood"), std::string::npos);
    EXPECT_NE(error_of(R"({"fps": 0})").find("fps"), std::string::npos);
    EXPECT_NE(error_of(R"({"anatomy": {"motion": {"path": [{"t_s": 1}, {"t_s": 0.5}]}}})").find("decrease"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"occluders": [{"radii_mm": [1, 0, 1]}]})").find("radii_mm"), std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"sigma_ref": 1}})").find("sigma_ref"), std::string::npos);
    EXPECT_NE(error_of("{not json").find("JSON"), std::string::npos);
}

// A fuzzer finding: "frames" as a number no int holds was cast regardless (undefined).
TEST(ScenarioJson, IntegersMustBeIntegersTheirFieldHolds) {
    EXPECT_NE(error_of(R"({"frames": 7777777000000000000000000000000040992764608243447777777777})").find("scenario.frames"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"frames": 3000000000})").find("integer"), std::string::npos);
    EXPECT_NE(error_of(R"({"frames": 2.5})").find("integer"), std::string::npos);
    EXPECT_NE(error_of(R"({"seed": -1})").find("scenario.seed"), std::string::npos);
    EXPECT_EQ(error_of(R"({"frames": 90, "seed": 18446744073709551615})"), "");
}

TEST(Scenario, HeadMotionMovesTheCameraNotTheAnatomy) {
    auto s = sim::make_scenario(test::square_mesh(50));
    s.head_motion.sway_amplitude_mm = Vec3(0, 0, 10);
    s.head_motion.sway_hz = 1.0;
    EXPECT_NEAR((s.T_world_rig(0.25).translation() - s.T_world_rig(0).translation()).z(), 10.0, 1e-9);
    EXPECT_TRUE(s.T_world_model(0.25).isApprox(s.T_world_model(0)));
}

TEST(ScenarioJson, SensorPresetFirstThenTheKeysBesideItAndEveryValueWrittenBack) {
    const auto realistic = sim::parse_scenario_json("{}", test::square_mesh(50));
    EXPECT_TRUE(realistic.sensor.multipath && realistic.sensor.incidence_bias && realistic.sensor.motion_blur)
        << "the default is the realistic model";
    const auto s = sim::parse_scenario_json(R"({"sensor": {"preset": "classic", "multipath": true,
                                                           "multipath_decay_mm": 30}})",
                                            test::square_mesh(50));
    EXPECT_TRUE(s.sensor.multipath);
    EXPECT_FALSE(s.sensor.incidence_bias);
    EXPECT_FALSE(s.sensor.correlated_noise);
    EXPECT_DOUBLE_EQ(s.sensor.multipath_decay_mm, 30.0);
    // What a recording's metadata says the frames were made with reads back as the same model.
    const std::string written = sim::sensor_model_json(s.sensor);
    const auto again = sim::parse_scenario_json("{\"sensor\": " + written + "}", test::square_mesh(50));
    EXPECT_EQ(sim::sensor_model_json(again.sensor), written);
    const auto ideal = sim::parse_scenario_json(R"({"sensor": {"preset": "ideal"}})", test::square_mesh(50));
    EXPECT_FALSE(ideal.sensor.depth_noise || ideal.sensor.material_bias || ideal.sensor.flying_pixels);
    EXPECT_TRUE(ideal.sensor.phase_wrap && ideal.sensor.low_signal);
}

TEST(ScenarioJson, SensorRefusalsNameTheKey) {
    EXPECT_NE(error_of(R"({"sensor": {"preset": "kind"}})").find("sensor.preset"), std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"preset": "kind"}})").find("realistic, classic, ideal"), std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"exposure_ms": 50}})").find("sensor.exposure_ms"), std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"incidence_share": 2}})").find("sensor.incidence_share"), std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"noise_fixed_share": 0.7, "noise_slow_share": 0.5}})").find("noise_fixed_share"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"sensor": {"multipth": true}})").find("multipth"), std::string::npos);
}

}  // namespace
}  // namespace easyreg
