// Every HOCLBF rocket scenario, loaded as a scenario file and flown by the sim layer's closed
// loop, lands with no failed step, every safety function satisfied at every control step and
// integrator sub-step and every input limit satisfied at every control step
// (docs/rocket.md §5). The thresholds and limits are read from the file itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "rocket_test_support.hpp"

namespace {

using namespace hoclbf;
using models::Rocket6DoF;

struct ScenarioRun {
  io::Scenario sc;
  sim::ClosedLoop loop;
  sim::RunSummary sum;
  explicit ScenarioRun(const std::string& file) : ScenarioRun(rocket_test::load(file)) {}
  explicit ScenarioRun(io::Scenario scenario) : sc(std::move(scenario)) {
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
    sum = loop.run();
  }
};

// A shipped scenario's text with one exact line replaced (the line must be there).
std::string edited_scenario(const std::string& file, const std::string& line,
                            const std::string& replacement) {
  std::ifstream in(rocket_test::scenario_path(file));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto at = text.find(line);
  EXPECT_NE(at, std::string::npos) << line;
  if (at != std::string::npos) text.replace(at, line.size(), replacement);
  return text;
}

const sim::SafetyMargin* margin(const sim::RunSummary& sum, const std::string& name) {
  for (const auto& m : sum.safety)
    if (m.name == name) return &m;
  return nullptr;
}

class RocketScenarioTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RocketScenarioTest, HoclbfLandsSafelyWithEveryStepFeasible) {
  const rocket_test::FileSettings file = rocket_test::read_file_settings(GetParam());
  const models::Rocket6DoFParameters& P = file.settings.vehicle;
  const models::RocketLandingRule& rule = file.landing;
  const ScenarioRun run(GetParam());
  const sim::RunSummary& sum = run.sum;
  const sim::RunLog& log = run.loop.log();
  EXPECT_EQ(sum.outcome, sim::Outcome::Landed) << sum.reason;

  // Touchdown against the file's thresholds.
  const models::RocketTouchdown td =
      models::rocket_touchdown(sum.final_state, file.settings.guidance.r_f);
  EXPECT_LE(td.lateral, rule.pad_radius);
  EXPECT_LE(td.speed, rule.speed_max);
  EXPECT_LE(td.tilt, rule.tilt_max);
  EXPECT_LE(td.rate, rule.rate_max);

  long failed = 0;
  double first_failure = -1.0;
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    if (sim::is_ok(log.status[static_cast<std::size_t>(k)])) continue;
    if (failed++ == 0) first_failure = log.time(k);
  }
  EXPECT_EQ(failed, 0) << "first failed step at t = " << first_failure;

  // Safety functions at every control step and integrator sub-step (the loop's margins), and
  // recomputed from the logged states at every control step.
  for (const char* name : {"dry_mass", "rate_limit"}) {
    const sim::SafetyMargin* m = margin(sum, name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_GE(m->at_substeps.value, 0.0) << name << " at t = " << m->at_substeps.time;
    EXPECT_GE(m->at_steps.value, 0.0) << name << " at t = " << m->at_steps.time;
  }
  const bool has_cone = P.glide_slope < std::numbers::pi / 2.0;
  const control::Controller& ctrl = rocket_test::controller_of(run.sc);
  bool inside = false;
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const Eigen::VectorXd x = log.state.col(k);
    ASSERT_GE(x(Rocket6DoF::kMass) - P.m_dry, 0.0) << "t = " << log.time(k);
    ASSERT_GE(P.omega_max * P.omega_max - x.segment<3>(Rocket6DoF::kRate).squaredNorm(), 0.0)
        << "t = " << log.time(k);
    if (!has_cone) continue;
    const Eigen::Vector3d r = x.segment<3>(Rocket6DoF::kPosition);
    inside = inside || models::inside_glide_slope(r, P);
    if (inside) {
      ASSERT_GE(models::glide_slope_h(r, P), 0.0) << "t = " << log.time(k);
    }
  }
  if (has_cone) {
    EXPECT_TRUE(inside) << "never entered the glide-slope cone";
    EXPECT_TRUE(ctrl.cbf_active(models::kRocketCbfGlideSlope));
    const sim::SafetyMargin* m = margin(sum, "glide_slope");
    ASSERT_NE(m, nullptr);
    EXPECT_GE(m->at_substeps.value, 0.0) << "at t = " << m->at_substeps.time;
    EXPECT_GE(m->at_steps.value, 0.0) << "at t = " << m->at_steps.time;
  } else {
    EXPECT_EQ(margin(sum, "glide_slope"), nullptr);
  }

  // Input limits at every control step (the input is held over the period).
  constexpr double kTol = 1e-7;  // interior-point solution accuracy
  const double cos_gimbal = std::cos(P.gimbal_max);
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const Eigen::Vector3d T = log.input.col(k).head<3>();
    ASSERT_LE(T.norm() - P.T_max, kTol) << "t = " << log.time(k);
    ASSERT_LE(cos_gimbal * T.norm() - T(2), kTol) << "t = " << log.time(k);
    ASSERT_LE(P.T_min - T(2), kTol) << "t = " << log.time(k);
    ASSERT_LE(std::abs(log.input(Rocket6DoF::kRollTorque, k)) - P.roll_torque_max, kTol)
        << "t = " << log.time(k);
  }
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
  ScenarioRun run("rocket_glide_slope_45deg.toml");
  const Eigen::Vector3d r0 = run.sc.x0.segment<3>(Rocket6DoF::kPosition);
  EXPECT_LT(
      models::glide_slope_h(
          r0, rocket_test::read_file_settings("rocket_glide_slope_45deg.toml").settings.vehicle),
      0.0);
  EXPECT_TRUE(rocket_test::controller_of(run.sc).cbf_active(models::kRocketCbfGlideSlope));
}

// The 60° reference start with a roll-rate dispersion ω₀,z = 0.1 (docs/rocket.md §3): the
// rate CLF drives ω_z to its target 0 through the roll torque. The roll_torque_max line is
// replaced and `extra` appended to the file's text.
io::Scenario roll_rate_start(const std::string& roll_torque_line, const std::string& extra = "") {
  std::string text = edited_scenario("rocket_glide_slope_60deg.toml", "omega = [0.0, 0.0, 0.0]",
                                     "omega = [0.0, 0.0, 0.1]");
  const std::string key = "roll_torque_max = 0.002";
  const auto at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) text.replace(at, key.size(), roll_torque_line);
  return io::parse_scenario(text + extra, "roll_rate_start.toml");
}

TEST(RocketRoll, RollRateDispersionIsNulledAndTheRunLandsWithinTheRateThreshold) {
  const rocket_test::FileSettings file =
      rocket_test::read_file_settings("rocket_glide_slope_60deg.toml");
  const ScenarioRun run(roll_rate_start("roll_torque_max = 0.002"));
  ASSERT_EQ(run.sc.x0(Rocket6DoF::kRate + 2), 0.1);
  EXPECT_EQ(run.sum.outcome, sim::Outcome::Landed) << run.sum.reason;
  std::printf("  omega0_z = 0.1: %s at t_f = %.4f\n",
              std::string(sim::to_string(run.sum.outcome)).c_str(), run.sum.final_time);
  const models::RocketTouchdown td =
      models::rocket_touchdown(run.sum.final_state, file.settings.guidance.r_f);
  EXPECT_LE(td.rate, file.landing.rate_max);
  // Nulled early, not just by touchdown: at τ_max = 2e-3 (J_zz = 0.01) ω_z = 0.1 needs 0.5
  // time units at the limit; allow 3.
  const sim::RunLog& log = run.loop.log();
  for (Eigen::Index k = 0; k < log.rows; ++k)
    if (log.time(k) >= 3.0) {
      EXPECT_LT(std::abs(log.state(Rocket6DoF::kRate + 2, k)), 1e-3) << "t = " << log.time(k);
      break;
    }
}

TEST(RocketRoll, RollTorqueStaysWithinItsLimitAtEveryStepOfTheRollRateRun) {
  const ScenarioRun run(roll_rate_start("roll_torque_max = 0.002"));
  const sim::RunLog& log = run.loop.log();
  ASSERT_GT(log.rows, 0);
  double largest = 0.0;
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const double tau = std::abs(log.input(Rocket6DoF::kRollTorque, k));
    ASSERT_LE(tau, 0.002 + 1e-9) << "t = " << log.time(k);
    largest = std::max(largest, tau);
  }
  EXPECT_GT(largest, 0.5 * 0.002);  // the dispersion really calls on the actuator
}

TEST(RocketRoll, WithoutRollTorqueTheRollRateStaysAndTheLandingRuleFails) {
  // τ_max = 0 (the box 0 ≤ τ ≤ 0) is the vehicle without roll control: every step still
  // solves, ω_z keeps its initial value, and ‖ω‖ ≤ rate_max fails at touchdown (the terminal
  // gate off: with it the vehicle waits above the pad, next test).
  const ScenarioRun run(
      roll_rate_start("roll_torque_max = 0.0", "\n[controller.terminal]\naltitude = 0.0\n"));
  const sim::RunLog& log = run.loop.log();
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    ASSERT_TRUE(sim::is_ok(log.status[static_cast<std::size_t>(k)])) << "t = " << log.time(k);
    ASSERT_LE(std::abs(log.input(Rocket6DoF::kRollTorque, k)), 1e-9) << "t = " << log.time(k);
  }
  EXPECT_NEAR(run.sum.final_state(Rocket6DoF::kRate + 2), 0.1, 2e-2);
  EXPECT_EQ(run.sum.outcome, sim::Outcome::Failed) << run.sum.reason;
}

TEST(RocketRoll, WithoutRollTorqueAnUnboundedTerminalGateHoldsTheVehicleAboveThePad) {
  // ‖ω‖ = ω_z = 0.1 cannot settle: the gate without a bound on its wait (wait = 0,
  // docs/rocket.md §3) holds the descent at z_t; the run ends at t_max.
  const rocket_test::FileSettings file =
      rocket_test::read_file_settings("rocket_glide_slope_60deg.toml");
  const ScenarioRun run(
      roll_rate_start("roll_torque_max = 0.0", "\n[controller.terminal]\nwait = 0.0\n"));
  EXPECT_EQ(run.sum.outcome, sim::Outcome::TimeLimit) << run.sum.reason;
  const double z_t = 2.0 * file.landing.stop_epsilon;  // the gate's default altitude
  const sim::RunLog& log = run.loop.log();
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    if (log.time(k) < 30.0) continue;
    ASSERT_GT(log.state(Rocket6DoF::kPosition + 2, k), 0.5 * z_t) << "t = " << log.time(k);
  }
}

TEST(RocketRoll, WithoutRollTorqueTheBoundedTerminalGateWaitsItsBoundThenLetsTheVehicleDown) {
  // The default bound: the gate holds for at least T_w = 4 ln 2 / k_v of held time, and the
  // hold is gone after 2 T_w, so the run touches down long before t_max (here just outside
  // the rate threshold: ω_z = 0.1 is the threshold itself).
  const rocket_test::FileSettings file =
      rocket_test::read_file_settings("rocket_glide_slope_60deg.toml");
  const double wait = file.settings.terminal.wait;
  ASSERT_NEAR(wait, 4.0 * std::numbers::ln2 / file.settings.guidance.k_v, 1e-12);
  const ScenarioRun free(
      roll_rate_start("roll_torque_max = 0.0", "\n[controller.terminal]\naltitude = 0.0\n"));
  const ScenarioRun bounded(roll_rate_start("roll_torque_max = 0.0"));
  std::printf("  no roll torque: gate off t_f = %.3f, bounded gate t_f = %.3f (T_w = %.3f)\n",
              free.sum.final_time, bounded.sum.final_time, wait);
  EXPECT_NE(bounded.sum.outcome, sim::Outcome::TimeLimit) << bounded.sum.reason;
  EXPECT_GT(bounded.sum.final_time, free.sum.final_time + wait);
  EXPECT_LT(bounded.sum.final_time, bounded.sc.loop.t_max - wait);
}

}  // namespace
