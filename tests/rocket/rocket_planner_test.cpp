// The navigational planner law (docs/rocket.md §3.3): the online SCvx plan's interpolation,
// re-plans (continuity, a failed one keeping the old plan), the 60° scenario flown with it,
// and its scenario keys' file:line errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/scvx/rocket_planner.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace hoclbf {
namespace {

using models::Rocket6DoF;

scvx::RocketPlannerSettings small_settings() {
  scvx::RocketPlannerSettings s;
  s.scvx.K = 10;
  s.replan_period = 0.5;
  s.replan_latency = 0.2;
  s.tilt_max = 25.0 * std::numbers::pi / 180.0;
  return s;
}

models::Rocket6DoFParameters vehicle60() {
  models::Rocket6DoFParameters p;
  p.glide_slope = 60.0 * std::numbers::pi / 180.0;
  return p;
}

Eigen::VectorXd start60() {
  return Rocket6DoF::make_state(2.0, Eigen::Vector3d(3.0, 3.0, 4.0),
                                Eigen::Vector3d(0.0, 0.0, -1.5),
                                Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
}

scvx::RocketPlanner planner60() {
  return scvx::RocketPlanner(vehicle60(), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -0.1),
                             small_settings());
}

TEST(RocketPlanner, SampleEqualsThePlansNodesAndIsTheirFirstOrderHoldBetween) {
  scvx::RocketPlanner planner = planner60();
  scvx::RocketReplanRecord rec;
  const scvx::RocketPlan plan = planner.plan_from(0.0, start60(), nullptr, rec);
  ASSERT_TRUE(plan.valid()) << scvx::to_string(rec.status);
  const int K = static_cast<int>(plan.X.cols());
  const double dt = plan.sigma / (K - 1);
  models::RocketPlanSample s;
  for (int k = 0; k < K; ++k) {
    plan.sample(k * dt, s);
    const Eigen::Vector4d q = plan.X.col(k).segment<4>(Rocket6DoF::kAttitude);
    const Eigen::Matrix3d c = math::dcm(q);
    // Independent of the stored inertial copies: from the plan's own state and input.
    EXPECT_LT((s.r - plan.X.col(k).segment<3>(Rocket6DoF::kPosition)).norm(), 1e-9) << k;
    EXPECT_LT((s.v - c * plan.X.col(k).segment<3>(Rocket6DoF::kVelocity)).norm(), 1e-9) << k;
    EXPECT_LT((s.thrust_I - c * plan.U.col(k).head<3>()).norm(), 1e-9) << k;
    EXPECT_LT((s.thrust_B - plan.U.col(k).head<3>()).norm(), 1e-9) << k;
    EXPECT_NEAR(s.m, plan.X(Rocket6DoF::kMass, k), 1e-12) << k;
  }
  // A quarter into interval 3: 3/4 of node 3 plus 1/4 of node 4 (the first-order hold).
  plan.sample(3.25 * dt, s);
  const Eigen::Vector3d r = 0.75 * plan.X.col(3).segment<3>(Rocket6DoF::kPosition) +
                            0.25 * plan.X.col(4).segment<3>(Rocket6DoF::kPosition);
  const Eigen::Vector3d T = 0.75 * plan.U.col(3).head<3>() + 0.25 * plan.U.col(4).head<3>();
  EXPECT_LT((s.r - r).norm(), 1e-9);
  EXPECT_LT((s.thrust_B - T).norm(), 1e-9);
}

TEST(RocketPlanner, AReplanFromTheStateOnThePlanKeepsTheDesiredStateContinuous) {
  // The scenario's 20 nodes: the state between nodes is the plan's first-order hold, whose
  // distance from the flown dynamics shrinks with the node spacing.
  scvx::RocketPlannerSettings settings = small_settings();
  settings.scvx.K = 20;
  scvx::RocketPlanner planner(vehicle60(), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -0.1),
                              settings);
  planner.reset(start60());
  planner.prepare(0.0, start60());
  ASSERT_EQ(planner.active().id, 0);
  const scvx::RocketPlan first = planner.active();
  // The vehicle exactly on the plan at t = 0.5: the state of the plan's FOH at that time.
  models::RocketPlanSample s;
  first.sample(0.5, s);
  Eigen::VectorXd x = start60();
  x(Rocket6DoF::kMass) = s.m;
  x.segment<3>(Rocket6DoF::kPosition) = s.r;
  x.segment<4>(Rocket6DoF::kAttitude) = s.q;
  x.segment<3>(Rocket6DoF::kVelocity) = math::dcm(s.q).transpose() * s.v;
  x.segment<3>(Rocket6DoF::kRate) = s.omega;
  planner.prepare(0.5, x);
  ASSERT_EQ(planner.records().size(), 2u);
  ASSERT_EQ(planner.records()[1].status, scvx::Status::Converged);
  EXPECT_TRUE(planner.records()[1].warm);
  planner.prepare(0.6, x);
  EXPECT_EQ(planner.active().id, 0) << "the re-plan must wait out its latency";
  models::RocketPlanSample before, after;
  ASSERT_TRUE(planner.sample(0.7, before));
  planner.prepare(0.7, x);
  EXPECT_EQ(planner.active().id, 1);
  ASSERT_TRUE(planner.sample(0.7, after));
  // The landing's scale is ‖r(0)‖ ≈ 5.8: the hand-over moves the desired state little.
  EXPECT_LT((after.r - before.r).norm(), 0.05);
  EXPECT_LT((after.v - before.v).norm(), 0.1);
  EXPECT_NEAR(after.m, before.m, 0.01);
}

TEST(RocketPlanner, AFailedReplanKeepsTheOldPlan) {
  scvx::RocketPlanner planner = planner60();
  planner.reset(start60());
  planner.prepare(0.0, start60());
  ASSERT_EQ(planner.active().id, 0);
  const double end = planner.active().t_end();
  // A sensed mass below m_dry: no landing problem from there.
  Eigen::VectorXd bad = start60();
  bad(Rocket6DoF::kMass) = 0.5;
  planner.prepare(0.5, bad);
  planner.prepare(0.7, bad);
  ASSERT_EQ(planner.records().size(), 2u);
  EXPECT_NE(planner.records()[1].status, scvx::Status::Converged);
  EXPECT_TRUE(std::isnan(planner.records()[1].t_active));
  EXPECT_EQ(planner.active().id, 0);
  EXPECT_EQ(planner.active().t_end(), end);
  models::RocketPlanSample s;
  EXPECT_TRUE(planner.sample(0.7, s));
  EXPECT_FALSE(planner.sample(end + 0.1, s)) << "past its end the field flies";
}

std::string shipped(const char* name) {
  std::ifstream in(std::string(HOCLBF_SCENARIO_DIR) + "/" + name);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RocketPlannerScenario, SixtyDegreesLandsSafelyWithoutInfeasibleSteps) {
  io::register_rocket6dof_model();
  io::Scenario sc = io::parse_scenario(shipped("rocket_glide_slope_60deg_scvx_plan.toml"),
                                       "rocket_glide_slope_60deg_scvx_plan.toml");
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  const sim::RunSummary sum = loop.run();
  const io::RocketRunMetrics m =
      io::rocket_run_metrics(loop.layout(), loop.log(), sum, loop.settings());
  EXPECT_EQ(m.outcome, "landed");
  EXPECT_EQ(m.infeasible_steps, 0);
  EXPECT_FALSE(m.substep_violation);
  const scvx::RocketPlanner* planner = io::rocket_planner(*sc.parts.law);
  ASSERT_NE(planner, nullptr);
  ASSERT_FALSE(planner->records().empty());
  EXPECT_EQ(planner->records().front().status, scvx::Status::Converged);
}

std::string error_of(const std::string& text) {
  io::register_rocket6dof_model();
  try {
    io::parse_scenario(text, "bad.toml");
  } catch (const io::ScenarioError& e) {
    return e.what();
  }
  return "no error";
}

int line_of(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  EXPECT_NE(at, std::string::npos) << what;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(RocketPlannerScenario, ALatencyLongerThanThePeriodIsAnErrorAtItsLine) {
  const std::string text = replaced(shipped("rocket_glide_slope_60deg_scvx_plan.toml"),
                                    "replan_latency = 0.2", "replan_latency = 0.7");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(line_of(text, "replan_latency = 0.7")) +
                   ": controller.guidance.plan.replan_latency"),
            std::string::npos)
      << e;
}

TEST(RocketPlannerScenario, AnUnknownPlanKeyIsAnErrorAtItsLine) {
  const std::string text = replaced(shipped("rocket_glide_slope_60deg_scvx_plan.toml"),
                                    "min_horizon = 1.0", "min_horizont = 1.0");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(line_of(text, "min_horizont")) +
                   ": controller.guidance.plan.min_horizont"),
            std::string::npos)
      << e;
}

TEST(RocketPlannerScenario, APlanTableWithAnotherLawIsAnError) {
  const std::string text = replaced(shipped("rocket_glide_slope_60deg_scvx_plan.toml"),
                                    "law = \"scvx_plan\"", "law = \"zem_zev\"");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(line_of(text, "[controller.guidance.plan]"))),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("scvx_plan"), std::string::npos) << e;
}

}  // namespace
}  // namespace hoclbf
