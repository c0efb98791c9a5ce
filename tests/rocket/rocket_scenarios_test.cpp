// Every HOCLBF rocket scenario lands with no failed step and every safety function and input
// limit satisfied at every control step and RK4 sub-step (docs/rocket.md §5).
#include <gtest/gtest.h>

#include <string>

#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "rocket_landing_harness.hpp"

namespace {

using namespace hoclbf;

rocket_test::LandingRun run_scenario(const std::string& file, io::RocketScenario& sc) {
  sc = io::load_rocket_scenario(std::string(HOCLBF_SCENARIO_DIR) + "/" + file);
  models::RocketController ctrl(sc.settings, sc.x0);
  rocket_test::LandingSimSettings s;
  s.dt = sc.dt;
  s.t_max = sc.t_max;
  s.rk4_substeps = sc.rk4_substeps;
  s.stop_epsilon = sc.stop_epsilon;
  return rocket_test::simulate_landing(ctrl, sc.x0, s);
}

class RocketScenarioTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RocketScenarioTest, HoclbfLandsSafelyWithEveryStepFeasible) {
  io::RocketScenario sc;
  const rocket_test::LandingRun run = run_scenario(GetParam(), sc);
  const io::RocketLandingThresholds& th = sc.thresholds;
  EXPECT_TRUE(run.contact) << "no touchdown within t_max = " << sc.t_max;
  EXPECT_LE(run.landing_error(), th.pad_radius);
  EXPECT_LE(run.touchdown_speed(), th.speed_max);
  EXPECT_LE(run.tilt(), th.tilt_max);
  EXPECT_LE(run.rate(), th.rate_max);
  EXPECT_EQ(run.not_solved, 0) << "first failed step at t = " << run.first_failure_time;
  // Safety functions at every control step and RK4 sub-step.
  EXPECT_GE(run.min_dry_mass, 0.0);
  EXPECT_GE(run.min_rate, 0.0);
  if (sc.settings.vehicle.glide_slope < 1.5707963) {
    EXPECT_TRUE(run.glide_ever_active) << "never entered the glide-slope cone";
    EXPECT_GE(run.min_glide, 0.0);
  }
  // Input limits at every control step (the input is held over the period).
  constexpr double kTol = 1e-7;  // interior-point solution accuracy
  EXPECT_LE(run.max_thrust_violation, kTol);
  EXPECT_LE(run.max_gimbal_violation, kTol);
  EXPECT_LE(run.max_tmin_violation, kTol);
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, RocketScenarioTest,
    ::testing::Values("rocket_high_velocity_60deg.toml", "rocket_glide_slope_90deg.toml",
                      "rocket_glide_slope_75deg.toml", "rocket_glide_slope_60deg.toml",
                      "rocket_glide_slope_45deg.toml", "rocket_szmuk_70deg.toml"),
    [](const auto& info) {
      std::string n = info.param;
      return n.substr(0, n.find('.'));
    });

TEST(RocketScenario, FortyFiveDegreeStartIsOutsideTheConeAndEntersIt) {
  io::RocketScenario sc;
  const rocket_test::LandingRun run = run_scenario("rocket_glide_slope_45deg.toml", sc);
  const Eigen::Vector3d r0 = sc.x0.segment<3>(models::Rocket6DoF::kPosition);
  EXPECT_LT(models::glide_slope_h(r0, sc.settings.vehicle.glide_slope), 0.0);
  EXPECT_TRUE(run.glide_ever_active);
}

}  // namespace
