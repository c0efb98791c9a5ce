// The rocket through the sim layer's closed loop (sim::RocketSystem built by the "rocket6dof"
// scenario model, docs/rocket.md §7): the 60° landing cross-checked against the independent
// fixed-step loop of rocket_landing_harness.hpp, allocation-free stepping, the landing
// classification and the builder's setup errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include "allocation_counter.hpp"

#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/rocket_system.hpp"
#include "rocket_landing_harness.hpp"

namespace {

using namespace hoclbf;
using R = models::Rocket6DoF;

std::string scenario(const char* name) {
  return std::string(HOCLBF_SCENARIO_DIR) + "/" + name;
}

io::Scenario load(const char* name) {
  io::register_rocket6dof_model();
  return io::load_scenario(scenario(name));
}

TEST(RocketClosedLoop, SixtyDegreeRunLandsLikeTheIndependentHarness) {
  io::Scenario sc = load("rocket_high_velocity_60deg.toml");
  sim::ClosedLoop loop;
  loop.setup(*sc.system, sc.loop, sc.x0);
  const sim::RunSummary sum = loop.run();
  ASSERT_EQ(sum.outcome, sim::Outcome::Landed) << sum.reason;

  // Reference: the same controller on the harness's own RK4 loop, whose stop rule is checked
  // at control steps (the simulator locates the arrival event inside the sub-step, so the
  // two end at most one control period apart).
  const io::RocketScenario rs =
      io::load_rocket_scenario(scenario("rocket_high_velocity_60deg.toml"));
  models::RocketController ctrl(rs.settings, rs.x0);
  rocket_test::LandingSimSettings hs;
  hs.dt = rs.dt;
  hs.t_max = rs.t_max;
  hs.rk4_substeps = rs.rk4_substeps;
  hs.stop_epsilon = rs.stop_epsilon;
  const rocket_test::LandingRun ref = rocket_test::simulate_landing(ctrl, rs.x0, hs);
  ASSERT_TRUE(ref.stop_rule);
  EXPECT_NEAR(sum.final_time, ref.t_final, rs.dt);
  const Eigen::VectorXd& xf = sum.final_state;
  EXPECT_NEAR(xf.segment<2>(R::kPosition).norm(), ref.landing_error(), 0.01);
  EXPECT_NEAR(xf.segment<3>(R::kVelocity).norm(), ref.touchdown_speed(), 0.01);
  EXPECT_NEAR(xf(R::kMass), ref.x_final(R::kMass), 1e-3);
}

TEST(RocketClosedLoop, HoclbfRunsHaveNoFailedStepAndNoSubstepViolation) {
  for (const char* f : {"rocket_high_velocity_60deg.toml", "rocket_glide_slope_45deg.toml"}) {
    io::Scenario sc = load(f);
    sim::ClosedLoop loop;
    loop.setup(*sc.system, sc.loop, sc.x0);
    const sim::RunSummary sum = loop.run();
    EXPECT_EQ(sum.outcome, sim::Outcome::Landed) << f << ": " << sum.reason;
    EXPECT_EQ(sum.status_counts[static_cast<std::size_t>(sim::StepStatus::Ok)], sum.steps) << f;
    ASSERT_EQ(sum.safety.size(), 3u);
    for (const auto& m : sum.safety) {
      EXPECT_GE(m.at_substeps.value, 0.0) << f << ": " << m.name;
      EXPECT_TRUE(std::isfinite(m.at_substeps.value)) << f << ": " << m.name;
    }
  }
}

TEST(RocketClosedLoop, StepAllocatesNothing) {
  io::Scenario sc = load("rocket_high_velocity_60deg.toml");
  sim::ClosedLoop loop;
  loop.setup(*sc.system, sc.loop, sc.x0);
  ASSERT_TRUE(loop.step());  // the first step resets the glide-slope latch
  hoclbf::testing::AllocationCounter counter;
  for (int k = 0; k < 200 && loop.step(); ++k) {
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_FALSE(loop.finished());
}

TEST(RocketClosedLoop, GlideSlopeIsNoSafetyMarginBeforeTheVehicleEntersTheCone) {
  io::Scenario sc = load("rocket_glide_slope_45deg.toml");
  auto& sys = dynamic_cast<sim::RocketSystem&>(*sc.system);
  sys.reset();
  Eigen::VectorXd h(3);
  sys.safety(0.0, sc.x0, h);
  // 45°, r = (3, 3, 4): h = 16 − 18 < 0 outside the cone, before any step latched it.
  EXPECT_LT(models::glide_slope_h(sc.x0.segment<3>(R::kPosition), std::numbers::pi / 4), 0.0);
  EXPECT_TRUE(std::isinf(h(2)) && h(2) > 0.0);
  EXPECT_DOUBLE_EQ(h(0), sc.x0(R::kMass) - 1.0);
}

TEST(RocketClosedLoop, ArrivalOffThePadIsAFailedLanding) {
  io::Scenario sc = load("rocket_high_velocity_60deg.toml");
  const auto& sys = dynamic_cast<const sim::RocketSystem&>(*sc.system);
  Eigen::VectorXd x = R::make_state(1.5, Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Vector3d::Zero(),
                                    Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector3d::Zero());
  EXPECT_EQ(sys.classify_event(sim::RocketSystem::kEventArrival, 1.0, x).outcome,
            sim::Outcome::Landed);
  x(R::kPosition) = 0.6;  // pad radius 0.5
  EXPECT_EQ(sys.classify_event(sim::RocketSystem::kEventGround, 1.0, x).outcome,
            sim::Outcome::Failed);
  x(R::kPosition) = 0.0;
  x(R::kVelocity + 2) = -0.5;  // speed_max 0.3
  EXPECT_EQ(sys.classify_event(sim::RocketSystem::kEventGround, 1.0, x).outcome,
            sim::Outcome::Failed);
}

TEST(RocketClosedLoop, TargetOtherThanTheLandingSiteIsRejectedNamingTheKey) {
  io::register_rocket6dof_model();
  std::ifstream in(scenario("rocket_glide_slope_60deg.toml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from =
      "[target]                     # the landing site (= controller.guidance.r_f): logged "
      "distance\nr = [0.0, 0.0, 0.0]";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "[target]\nr = [0.0, 1.0, 0.0]");
  try {
    io::parse_scenario(text, "x.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("target.r"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("guidance.r_f[1]"), std::string::npos) << e.what();
  }
}

TEST(RocketClosedLoop, RegisteringTwiceIsHarmless) {
  io::register_rocket6dof_model();
  EXPECT_NO_THROW(io::register_rocket6dof_model());
  EXPECT_NE(io::find_model("rocket6dof"), nullptr);
}

}  // namespace
