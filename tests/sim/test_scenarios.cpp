// The shipped scenario files through the loader and the closed loop with the real HOCLBF
// controller: Example 1 against its closed form (docs/method.md §7), adaptive cruise
// against its safety function.
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace hoclbf::sim {
namespace {

const std::string kScenarios = std::string(HOCLBF_SOURCE_DIR) + "/scenarios/";

TEST(Example1Scenario, FollowsTheExponentialOverTheFirstHalfSecond) {
  io::Scenario sc = io::load_scenario(kScenarios + "example1.toml");
  ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  loop.run();
  const RunLog& log = loop.log();
  ASSERT_GT(log.rows, 0);
  ASSERT_GE(log.time(log.rows - 1), 0.5);
  int checked = 0;
  for (Eigen::Index k = 0; k < log.rows && log.time(k) <= 0.5; ++k, ++checked) {
    const double expected = std::exp(-10.0 * log.time(k));  // x₀ = (1, 1)
    ASSERT_NEAR(log.state(0, k), expected, 1e-3) << "t = " << log.time(k);
    ASSERT_NEAR(log.state(1, k), expected, 1e-3) << "t = " << log.time(k);
    ASSERT_TRUE(is_ok(log.status[static_cast<std::size_t>(k)])) << "t = " << log.time(k);
  }
  EXPECT_GT(checked, 100);
}

TEST(Example1Scenario, FirstInputIsSixteenPerComponent) {
  io::Scenario sc = io::load_scenario(kScenarios + "example1.toml");
  ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  ASSERT_TRUE(loop.step());
  // u(0) = (2·1 + 2)² (docs/method.md §7); the solver's tolerance bounds the error.
  EXPECT_NEAR(loop.log().input(0, 0), 16.0, 1e-5);
  EXPECT_NEAR(loop.log().input(1, 0), 16.0, 1e-5);
}

TEST(Example1Scenario, ConvergesByTheStopRule) {
  io::Scenario sc = io::load_scenario(kScenarios + "example1.toml");
  ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Converged) << sum.reason;
  // ‖x‖ = √2·e^{−10t} < ε first at t = ln(√2/ε)/10 (continuous closed form; the sampled
  // trajectory lags by O(dt)).
  EXPECT_NEAR(sum.final_time, std::log(std::sqrt(2.0) / sc.loop.stop_epsilon) / 10.0, 0.01);
}

TEST(Example1Scenario, SteppingWithTheRealControllerAllocatesNothing) {
  io::Scenario sc = io::load_scenario(kScenarios + "example1.toml");
  ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  int steps = 0;
  hoclbf::testing::AllocationCounter counter;
  while (loop.step() && steps < 500) ++steps;
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(steps, 500);
}

TEST(AdaptiveCruiseScenario, HeadwayBarrierHoldsAtEveryStepAndSubstep) {
  io::Scenario sc = io::load_scenario(kScenarios + "adaptive_cruise.toml");
  ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  const RunSummary sum = loop.run();
  ASSERT_EQ(sum.safety.size(), 1u);
  EXPECT_EQ(sum.safety[0].name, "headway");
  const RunLog& log = loop.log();
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    // Recomputed from the logged state (h = z − T_h·v, T_h = 1.8 s): independent of the
    // controller's own report.
    const double h = log.state(1, k) - 1.8 * log.state(0, k);
    ASSERT_GE(h, 0.0) << "t = " << log.time(k);
    ASSERT_NEAR(log.cbf(0, k), h, 1e-9);
  }
  EXPECT_GE(sum.safety[0].at_steps.value, 0.0);
  EXPECT_GE(sum.safety[0].at_substeps.value, 0.0) << "t = " << sum.safety[0].at_substeps.time;
  // The barrier is active (the follower closes in on the slower lead car), so the check
  // above is not vacuous.
  EXPECT_LT(sum.safety[0].at_substeps.value, 1.0);
  EXPECT_EQ(sum.status_counts[static_cast<int>(StepStatus::Infeasible)], 0);
}

}  // namespace
}  // namespace hoclbf::sim
