// Closed-loop simulator (docs/simulation.md) against closed-form trajectories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "allocation_counter.hpp"
#include "hoclbf/control/system.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/plant.hpp"
#include "hoclbf/sim/uncertainty.hpp"
#include "test_systems.hpp"

namespace hoclbf::sim {
namespace {

using testing::BlowUp;
using testing::Descent;
using testing::DipBetweenSteps;
using testing::Example1ClosedForm;
using testing::Example1Plant;
using testing::FailingIntegrator;
using testing::FallbackLaw;
using testing::FreeFall;
using testing::IntegratorPlant;

// Exact sampled-data solution of Example 1 under zero-order hold: over a period the input
// is fixed at u = (2x_k + 2)², so ẋ = 10x² − b x with b = 5(2x_k + 2), a Bernoulli equation:
// 1/x(τ) = 10/b + (1/x_k − 10/b)e^{bτ}. (As dt → 0 this tends to x₀e^{−10t}.)
double zoh_example1(double x0, double dt, int steps) {
  double x = x0;
  for (int k = 0; k < steps; ++k) {
    const double b = 5.0 * (2.0 * x + 2.0);
    x = 1.0 / (10.0 / b + (1.0 / x - 10.0 / b) * std::exp(b * dt));
  }
  return x;
}

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double a : v) x(i++) = a;
  return x;
}

TEST(ClosedLoop, Dopri5MatchesTheExactZeroOrderHoldSolution) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.dt = 0.01;
  s.t_max = 0.5;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 0.5}));
  const RunSummary sum = loop.run();
  const RunLog& log = loop.log();
  ASSERT_EQ(log.rows, 50);
  for (int k = 0; k < log.rows; ++k) {
    EXPECT_NEAR(log.state(0, k), zoh_example1(1.0, s.dt, k), 1e-8) << "k = " << k;
    EXPECT_NEAR(log.state(1, k), zoh_example1(0.5, s.dt, k), 1e-8) << "k = " << k;
  }
  EXPECT_NEAR(sum.final_state(0), zoh_example1(1.0, s.dt, 50), 1e-8);
  EXPECT_EQ(sum.outcome, Outcome::TimeLimit);
}

TEST(ClosedLoop, SmallDtApproachesTheContinuousExponential) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.dt = 2e-4;  // the zero-order-hold error is about 1.25·dt (docs/simulation.md)
  s.t_max = 0.5;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  loop.run();
  const RunLog& log = loop.log();
  for (Eigen::Index k = 0; k < log.rows; ++k)
    EXPECT_NEAR(log.state(0, k), std::exp(-10.0 * log.time(k)), 1e-3);
}

TEST(ClosedLoop, Rk4MatchesTheExactZeroOrderHoldSolution) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.integrator = Integrator::Rk4;
  s.rk4_substeps = 4;
  s.t_max = 0.5;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  loop.run();
  const RunLog& log = loop.log();
  for (int k = 0; k < log.rows; ++k) EXPECT_NEAR(log.state(0, k), zoh_example1(1.0, s.dt, k), 1e-6);
}

TEST(ClosedLoop, LogsInputAndClfOfEveryStep) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.t_max = 0.1;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  loop.run();
  const RunLog& log = loop.log();
  EXPECT_DOUBLE_EQ(log.input(0, 0), 16.0);  // u(0) = (2·1 + 2)², docs/method.md §7
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const double x = log.state(0, k);
    EXPECT_DOUBLE_EQ(log.input(1, k), (2 * log.state(1, k) + 2) * (2 * log.state(1, k) + 2));
    EXPECT_DOUBLE_EQ(log.clf(0, k), x * x + log.state(1, k) * log.state(1, k));
    EXPECT_EQ(log.status[static_cast<std::size_t>(k)], StepStatus::Ok);
  }
}

TEST(ClosedLoop, SteppingAllocatesNothing) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.t_max = 0.5;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  std::size_t steps = 0;
  {
    hoclbf::testing::AllocationCounter counter;
    while (loop.step()) ++steps;
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(steps, 50u);
}

TEST(ClosedLoop, SteppingWithEventsAndSafetyAllocatesNothing) {
  FreeFall sys;
  LoopSettings s;
  s.t_max = 5.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 0.0}), &sys.events);
  hoclbf::testing::AllocationCounter counter;
  while (loop.step()) {
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(ClosedLoop, StopsWhenTheTargetDistanceFallsUnderEpsilon) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.dt = 0.01;
  s.t_max = 2.0;
  s.stop_epsilon = 1e-3;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  const RunSummary sum = loop.run();
  int first = 0;  // first step with ‖x_k‖ = √2·x_k < 1e-3 on the exact sampled solution
  while (std::sqrt(2.0) * zoh_example1(1.0, s.dt, first) >= 1e-3) ++first;
  EXPECT_EQ(sum.outcome, Outcome::Converged);
  EXPECT_NEAR(sum.final_time, first * s.dt, 1e-12);
  EXPECT_LT(sum.final_error, 1e-3);
}

TEST(ClosedLoop, StopWeightsSelectTheCheckedStates) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.t_max = 2.0;
  s.stop_epsilon = 1e-3;
  s.stop_weights = vec({1.0, 0.0});  // only x1, which starts at 0.5
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.5, 1.0}));
  const RunSummary sum = loop.run();
  int first = 0;
  while (zoh_example1(0.5, s.dt, first) >= 1e-3) ++first;
  EXPECT_NEAR(sum.final_time, first * s.dt, 1e-12);
}

TEST(ClosedLoop, TimeLimitGivesCeilOfTmaxOverDtSteps) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.dt = 0.03;
  s.t_max = 0.1;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.steps, 4);
  EXPECT_EQ(sum.outcome, Outcome::TimeLimit);
  EXPECT_NEAR(sum.final_time, 0.12, 1e-12);
}

TEST(ClosedLoop, HoldLastInputReappliesThePreviousInput) {
  FailingIntegrator sys(2, 3);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.6;
  s.failure_policy = FailurePolicy::HoldLastInput;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  const RunLog& log = loop.log();
  // Ok inputs are k + 1; steps 2 and 3 fail and hold u = 2.
  const double expected_u[] = {1, 2, 2, 2, 5, 6};
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(log.input(0, k), expected_u[k]) << k;
  EXPECT_EQ(log.status[2], StepStatus::Infeasible);
  EXPECT_EQ(log.action[2], PolicyAction::HoldLastInput);
  EXPECT_EQ(log.action[4], PolicyAction::None);
  EXPECT_EQ(sum.status_counts[static_cast<int>(StepStatus::Infeasible)], 2);
  EXPECT_EQ(sum.action_counts[static_cast<int>(PolicyAction::HoldLastInput)], 2);
  EXPECT_NEAR(sum.final_state(0), 0.1 * (1 + 2 + 2 + 2 + 5 + 6), 1e-12);
}

TEST(ClosedLoop, HoldLastInputOnTheFirstStepUsesTheFallback) {
  FailingIntegrator sys(0, 0);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.2;
  s.fallback_input = vec({-3.0});
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  loop.run();
  EXPECT_DOUBLE_EQ(loop.log().input(0, 0), -3.0);
}

TEST(ClosedLoop, ZeroInputPolicyAppliesZero) {
  FailingIntegrator sys(1, 1);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.3;
  s.failure_policy = FailurePolicy::ZeroInput;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  loop.run();
  EXPECT_DOUBLE_EQ(loop.log().input(0, 1), 0.0);
  EXPECT_EQ(loop.log().action[1], PolicyAction::ZeroInput);
}

TEST(ClosedLoop, FallbackInputPolicyAppliesTheGivenVector) {
  FailingIntegrator sys(1, 1);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.3;
  s.failure_policy = FailurePolicy::FallbackInput;
  s.fallback_input = vec({7.5});
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  loop.run();
  EXPECT_DOUBLE_EQ(loop.log().input(0, 1), 7.5);
}

TEST(ClosedLoop, StopPolicyEndsTheRunAsFailedAndLogsTheRow) {
  FailingIntegrator sys(2, 2);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 1.0;
  s.failure_policy = FailurePolicy::Stop;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Failed);
  EXPECT_EQ(sum.steps, 3);
  EXPECT_EQ(loop.log().action[2], PolicyAction::Stop);
  EXPECT_TRUE(std::isfinite(loop.log().input(0, 2)));
  EXPECT_NE(sum.reason.find("infeasible"), std::string::npos) << sum.reason;
  EXPECT_NE(sum.reason.find("test infeasibility"), std::string::npos) << sum.reason;
  EXPECT_NEAR(sum.final_state(0), 0.1 * (1 + 2), 1e-12);
}

TEST(ClosedLoop, NonFiniteInputIsTreatedAsAFailedStep) {
  FailingIntegrator sys(1, 1, /*nan_instead=*/true);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.3;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  loop.run();
  EXPECT_EQ(loop.log().status[1], StepStatus::InvalidInput);
  EXPECT_DOUBLE_EQ(loop.log().input(0, 1), 1.0);  // held from step 0
  EXPECT_TRUE(loop.state().allFinite());
}

TEST(ClosedLoop, LawFallbackInputIsAppliedInsteadOfThePolicyAndCounted) {
  IntegratorPlant plant;
  FallbackLaw law(1, 2);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.5;
  s.failure_policy = FailurePolicy::ZeroInput;  // must not act: the law has an input
  ClosedLoop loop;
  loop.setup(plant, law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  const RunLog& log = loop.log();
  EXPECT_EQ(log.action[1], PolicyAction::LawFallback);
  EXPECT_EQ(log.action[2], PolicyAction::LawFallback);
  EXPECT_EQ(log.action[3], PolicyAction::None);
  EXPECT_DOUBLE_EQ(log.input(0, 1), -2.0);
  EXPECT_DOUBLE_EQ(log.input(0, 2), -3.0);
  EXPECT_EQ(log.status[1], StepStatus::Infeasible);  // the primary's failure stays visible
  EXPECT_EQ(log.fallback[1], 2);
  EXPECT_EQ(log.fallback[3], 0);
  EXPECT_DOUBLE_EQ(log.slack(2), 0.2);
  EXPECT_EQ(sum.fallback_steps, 2);
  ASSERT_EQ(sum.fallback_levels.size(), 2u);
  EXPECT_EQ(sum.fallback_levels[0], 0);
  EXPECT_EQ(sum.fallback_levels[1], 2);
  EXPECT_DOUBLE_EQ(sum.max_slack, 0.2);
  EXPECT_NEAR(sum.max_slack_time, 0.2, 1e-12);
  EXPECT_EQ(sum.action_counts[static_cast<int>(PolicyAction::ZeroInput)], 0);
  EXPECT_NEAR(sum.final_state(0), 0.1 * (1 - 2 - 3 + 4 + 5), 1e-12);
}

TEST(ClosedLoop, FirstFailureKeepsTheMessageOfItsOwnStep) {
  IntegratorPlant plant;
  FallbackLaw law(2, 4);  // its message buffer is rewritten on every later step
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.7;
  ClosedLoop loop;
  loop.setup(plant, law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  ASSERT_TRUE(sum.first_failure.present());
  EXPECT_NEAR(sum.first_failure.time, 0.2, 1e-12);
  EXPECT_EQ(sum.first_failure.status, StepStatus::Infeasible);
  EXPECT_EQ(sum.first_failure.message, "2 wall vs u_limit");
  EXPECT_EQ(sum.first_failure.fallback_level, 2);
}

TEST(ClosedLoop, RunWithoutAFailedStepHasNoFirstFailure) {
  IntegratorPlant plant;
  FallbackLaw law(100, 100);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 0.3;
  ClosedLoop loop;
  loop.setup(plant, law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  EXPECT_FALSE(sum.first_failure.present());
  EXPECT_EQ(sum.fallback_steps, 0);
  EXPECT_TRUE(sum.fallback_levels.empty());
}

TEST(ClosedLoop, SteppingThroughLawFallbacksAllocatesNothing) {
  IntegratorPlant plant;
  FallbackLaw law(0, 1000);
  LoopSettings s;
  s.dt = 0.01;
  s.t_max = 1.0;
  ClosedLoop loop;
  loop.setup(plant, law, s, vec({0.0}));
  hoclbf::testing::AllocationCounter counter;
  while (loop.step()) {
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(loop.log().action[50], PolicyAction::LawFallback);
}

TEST(ClosedLoop, LandingThroughAViolatedSafetyFunctionIsLandedUnsafe) {
  Descent sys(0.5);  // h = x − 0.5 < 0 over the last half of the descent
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 5.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0}), &sys.events);
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::LandedUnsafe);
  EXPECT_FALSE(is_success(sum.outcome));
  EXPECT_EQ(to_string(sum.outcome), "landed_unsafe");
  ASSERT_EQ(sum.violated.size(), 1u);
  EXPECT_EQ(sum.violated[0], "floor");
  EXPECT_NE(sum.reason.find("touchdown"), std::string::npos) << sum.reason;
  EXPECT_NE(sum.reason.find("safety violated: floor"), std::string::npos) << sum.reason;
}

TEST(ClosedLoop, LandingWithEverySafetyFunctionNonNegativeIsLanded) {
  Descent sys(-0.5);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 5.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0}), &sys.events);
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Landed);
  EXPECT_TRUE(sum.violated.empty());
}

TEST(ClosedLoop, ConvergingThroughAViolatedSafetyFunctionIsConvergedUnsafe) {
  Descent sys(0.5);
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 5.0;
  s.stop_epsilon = 0.25;  // converges at x = 0.2 (target 0), after h < 0
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::ConvergedUnsafe);
  EXPECT_EQ(to_string(sum.outcome), "converged_unsafe");
}

TEST(ClosedLoop, SubstepCheckCatchesAViolationBetweenControlSteps) {
  DipBetweenSteps sys;
  LoopSettings s;
  s.dt = 0.01;
  s.t_max = 0.05;
  s.integrator = Integrator::Rk4;
  s.rk4_substeps = 10;  // sub-steps at x = 0.001 k, one of them the minimiser 0.015
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({0.0}));
  const RunSummary sum = loop.run();
  ASSERT_EQ(sum.safety.size(), 1u);
  EXPECT_GT(sum.safety[0].at_steps.value, 0.0);
  EXPECT_NEAR(sum.safety[0].at_substeps.value, -1e-6, 1e-12);
  EXPECT_NEAR(sum.safety[0].at_substeps.time, 0.015, 1e-12);
  EXPECT_NEAR(sum.safety[0].at_steps.value, 0.005 * 0.005 - 1e-6, 1e-15);
}

TEST(ClosedLoop, GroundContactIsLocatedInsideTheSubstep) {
  FreeFall sys;
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 5.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 0.0}), &sys.events);
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Stopped);
  EXPECT_EQ(sum.event_name, "ground_contact");
  EXPECT_NEAR(sum.final_time, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(sum.final_state(0), 0.0, 1e-9);
  EXPECT_NEAR(sum.final_state(1), -std::sqrt(2.0), 1e-9);
  EXPECT_EQ(sum.steps, 15);  // control steps at 0, 0.1, …, 1.4
}

TEST(ClosedLoop, IntegratorFailureEndsTheRunWithAFiniteState) {
  BlowUp sys;
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 2.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Failed);
  EXPECT_NE(sum.reason.find("integrator"), std::string::npos) << sum.reason;
  EXPECT_TRUE(sum.final_state.allFinite());
  // ẋ = x² from 1 blows up at t = 1: the step size collapses there.
  EXPECT_NEAR(sum.final_time, 1.0, 1e-6) << sum.reason;
}

TEST(ClosedLoop, NonFiniteStateEndsTheRunBeforeTheNextControlStep) {
  testing::NanAfterProjection sys;
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 1.0;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Failed);
  EXPECT_NE(sum.reason.find("non-finite state"), std::string::npos) << sum.reason;
  EXPECT_EQ(sys.law.controls, 2);
  EXPECT_EQ(sum.steps, 2);
}

TEST(ClosedLoop, SetupRejectsANonPositiveDtNamingTheValue) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.dt = -0.01;
  ClosedLoop loop;
  try {
    loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dt must be > 0, got -0.01"), std::string::npos)
        << e.what();
  }
}

// ẋ = u with u = 0 and RK4 at one sub-step: the cheapest loop, for runs of many steps.
struct ZeroIntegrator {
  IntegratorPlant plant;
  testing::ZeroLaw law{{}, 1, 1};
  static LoopSettings settings(double t_max, double dt) {
    LoopSettings s;
    s.t_max = t_max;
    s.dt = dt;
    s.integrator = Integrator::Rk4;
    s.rk4_substeps = 1;
    return s;
  }
};

TEST(ClosedLoop, LogHoldsTheStepsTakenNotTmaxOverDt) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.t_max = 1e5;  // 5e8 steps of dt; the run converges at t ≈ 0.73
  s.dt = 2e-4;
  s.stop_epsilon = 1e-3;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::Converged) << sum.reason;
  EXPECT_LT(sum.final_time, 1.0);
  EXPECT_LE(loop.log().capacity(), std::max(kReservedLogSteps, 2 * loop.log().rows));
}

TEST(ClosedLoop, LogKeepsEveryRowWhenItGrowsPastTheReservation) {
  ZeroIntegrator sys;
  const Eigen::Index steps = 3 * kReservedLogSteps + 5;
  const double dt = 0.5;  // exact in binary: t_k = k·dt exactly
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, ZeroIntegrator::settings(dt * static_cast<double>(steps), dt),
             vec({2.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::TimeLimit) << sum.reason;
  const RunLog& log = loop.log();
  ASSERT_EQ(log.rows, steps);
  // Doubled twice (8192 → 16384 → 24581): never past ceil(t_max/dt).
  EXPECT_EQ(log.capacity(), steps);
  for (Eigen::Index k = 0; k < steps; ++k) {
    ASSERT_EQ(log.time(k), dt * static_cast<double>(k)) << k;
    ASSERT_EQ(log.state(0, k), 2.0) << k;
    ASSERT_EQ(log.status[static_cast<std::size_t>(k)], StepStatus::Ok) << k;
  }
}

TEST(ClosedLoop, LogGrowthAllocatesOnlyWhenTheLogDoubles) {
  ZeroIntegrator sys;
  const Eigen::Index steps = 4 * kReservedLogSteps;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, ZeroIntegrator::settings(0.5 * static_cast<double>(steps), 0.5),
             vec({2.0}));
  hoclbf::testing::AllocationCounter counter;
  while (loop.step()) {
  }
  // Two doublings (8192 → 16384 → 32768 rows), each at most one allocation per buffer of
  // RunLog (15).
  EXPECT_GT(counter.count(), 0u);
  EXPECT_LE(counter.count(), 2u * 15u);
  EXPECT_EQ(loop.log().rows, steps);
}

TEST(ClosedLoop, RunLongerThanTheStepLimitEndsAtTimeLimitNamingTheLimit) {
  ZeroIntegrator sys;
  ClosedLoop loop;
  loop.setup(sys.plant, sys.law, ZeroIntegrator::settings(4e6, 1.0), vec({2.0}));
  const RunSummary sum = loop.run();
  EXPECT_EQ(sum.outcome, Outcome::TimeLimit);
  EXPECT_EQ(sum.steps, static_cast<Eigen::Index>(kMaxControlSteps));
  EXPECT_EQ(sum.reason,
            "control-step limit 1000000 reached at t = 1e+06 (t_max = 4e+06 would take "
            "4e+06 steps of dt = 1)");
}

TEST(ClosedLoop, HugeTmaxOverDtIsNoUndefinedCast) {
  ZeroIntegrator sys;
  ClosedLoop loop;
  // 1e308/5e-324 is inf: clamped to the step limit as a double, not cast to an integer.
  loop.setup(sys.plant, sys.law, ZeroIntegrator::settings(1e308, 5e-324), vec({2.0}));
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(loop.step());
  EXPECT_EQ(loop.log().rows, 3);
  EXPECT_EQ(loop.log().capacity(), kReservedLogSteps);
}

TEST(ClosedLoop, SetupRejectsAWrongSizedInitialState) {
  Example1ClosedForm sys;
  ClosedLoop loop;
  EXPECT_THROW(loop.setup(sys.plant, sys.law, LoopSettings{}, vec({1.0})), std::invalid_argument);
}

TEST(ClosedLoop, SetupRejectsAWrongSizedFallbackInput) {
  Example1ClosedForm sys;
  LoopSettings s;
  s.fallback_input = vec({1.0, 2.0, 3.0});
  ClosedLoop loop;
  EXPECT_THROW(loop.setup(sys.plant, sys.law, s, vec({1.0, 1.0})), std::invalid_argument);
}

// ṗ = v, v̇ = u + d: a control::System double integrator whose disturbance enters through
// E = (0, 1)ᵀ.
SystemPlant double_integrator() {
  control::System sys(
      2, 1, {},
      [](const auto& x, auto& f) {
        f(0) = x(1);
        f(1) = 0.0 * x(0);
      },
      [](const auto&, auto& B) {
        B.setZero();
        B(1, 0) = 1.0;
      });
  return SystemPlant(std::move(sys), testing::plant_layout({"p", "v"}, {}, {"u"}, {"d"}),
                     [](const Eigen::VectorXd&, Eigen::MatrixXd& E) {
                       E.setZero();
                       E(1, 0) = 1.0;
                     });
}

TEST(Disturbance, ConstantForceOnADoubleIntegratorGivesTheParabola) {
  SystemPlant plant = double_integrator();
  testing::ZeroLaw law({}, 2, 1);
  ConstantDisturbance wind(vec({0.3}));
  LoopSettings s;
  s.dt = 0.05;
  s.t_max = 1.0;
  ClosedLoop loop;
  loop.setup({.plant = &plant, .law = &law, .disturbance = &wind}, s, vec({0.5, -0.2}));
  const RunSummary sum = loop.run();
  const RunLog& log = loop.log();
  ASSERT_EQ(log.rows, 20);
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const double t = log.time(k);
    EXPECT_NEAR(log.state(0, k), 0.5 - 0.2 * t + 0.5 * 0.3 * t * t, 1e-12) << "t = " << t;
    EXPECT_NEAR(log.state(1, k), -0.2 + 0.3 * t, 1e-12) << "t = " << t;
  }
  EXPECT_NEAR(sum.final_state(0), 0.5 - 0.2 + 0.15, 1e-12);
  EXPECT_NEAR(sum.final_state(1), 0.1, 1e-12);
}

TEST(Disturbance, WithoutADisturbanceSourceThePlantCoasts) {
  SystemPlant plant = double_integrator();
  testing::ZeroLaw law({}, 2, 1);
  LoopSettings s;
  s.dt = 0.05;
  s.t_max = 1.0;
  ClosedLoop loop;
  loop.setup(plant, law, s, vec({0.5, -0.2}));
  const RunSummary sum = loop.run();
  EXPECT_NEAR(sum.final_state(0), 0.5 - 0.2, 1e-12);
  EXPECT_NEAR(sum.final_state(1), -0.2, 1e-12);
}

// On ẋ = u with u = 1 the true state is x₀ + t; the law checks that it receives x₀ + t + b,
// reports the received state as its CLF column and the state its safety function sees as
// its CBF column.
class BiasCheckingLaw final : public testing::NamedLaw {
 public:
  BiasCheckingLaw(double x0, double bias)
      : NamedLaw(testing::law_layout({"seen"}, {"true"}), 1, 1), x0_(x0), bias_(bias) {}
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& r) noexcept override {
    ++calls;
    if (std::abs(x(0) - (x0_ + t + bias_)) > 1e-12) ++mismatches;
    r.clf(0) = x(0);
    u(0) = 1.0;
  }
  void safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override {
    h(0) = x(0);
  }
  int calls = 0, mismatches = 0;

 private:
  double x0_, bias_;
};

TEST(Sensing, TheLawSeesTheBiasedEstimateWhileTheLogKeepsTheTrueState) {
  testing::IntegratorPlant plant;
  BiasCheckingLaw law(0.25, 0.5);
  testing::BiasSensing sensor(vec({0.5}));
  LoopSettings s;
  s.dt = 0.1;
  s.t_max = 1.0;
  ClosedLoop loop;
  loop.setup({.plant = &plant, .law = &law, .sensing = &sensor}, s, vec({0.25}));
  loop.run();
  const RunLog& log = loop.log();
  ASSERT_EQ(log.rows, 10);
  EXPECT_EQ(law.calls, 10);
  EXPECT_EQ(law.mismatches, 0);
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    EXPECT_NEAR(log.state(0, k), 0.25 + log.time(k), 1e-12) << k;   // true state
    EXPECT_NEAR(log.clf(0, k), log.state(0, k) + 0.5, 1e-12) << k;  // what the law saw
    EXPECT_DOUBLE_EQ(log.cbf(0, k), log.state(0, k)) << k;          // safety on the true state
  }
}

TEST(ClosedLoop, SetupRejectsALawOfAnotherStateDimensionNamingBoth) {
  Example1Plant plant;
  testing::ZeroLaw law({}, 3, 2);
  ClosedLoop loop;
  try {
    loop.setup(plant, law, LoopSettings{}, vec({1.0, 1.0}));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("state of 3 entries"), std::string::npos) << m;
    EXPECT_NE(m.find("plant has 2"), std::string::npos) << m;
  }
}

TEST(ClosedLoop, SetupRejectsALawOfAnotherInputDimensionNamingBoth) {
  Example1Plant plant;
  testing::ZeroLaw law({}, 2, 1);
  ClosedLoop loop;
  try {
    loop.setup(plant, law, LoopSettings{}, vec({1.0, 1.0}));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("produces 1 inputs"), std::string::npos) << m;
    EXPECT_NE(m.find("plant takes 2"), std::string::npos) << m;
  }
}

TEST(ClosedLoop, SteppingWithDisturbanceAndSensingAllocatesNothing) {
  SystemPlant plant = double_integrator();
  testing::ZeroLaw law({}, 2, 1);
  ConstantDisturbance wind(vec({0.3}));
  testing::BiasSensing sensor(vec({0.1, -0.1}));
  LoopSettings s;
  s.dt = 0.01;
  s.t_max = 0.5;
  ClosedLoop loop;
  loop.setup({.plant = &plant, .law = &law, .disturbance = &wind, .sensing = &sensor}, s,
             vec({0.0, 1.0}));
  std::size_t steps = 0;
  {
    hoclbf::testing::AllocationCounter counter;
    while (loop.step()) ++steps;
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_EQ(steps, 50u);
  EXPECT_NEAR(loop.state()(1), 1.0 + 0.3 * 0.5, 1e-12);  // the disturbance acted
}

TEST(StepTimeStats, MedianP99AndMaxOfKnownSamples) {
  Eigen::VectorXd v(200);
  for (int i = 0; i < 200; ++i) v(i) = 200 - i;  // 1 … 200, reversed
  const StepTimeStats st = step_time_stats(v, 200);
  EXPECT_DOUBLE_EQ(st.median_us, 100.5);
  EXPECT_DOUBLE_EQ(st.p99_us, 198.0);  // nearest rank: ceil(0.99·200) = 198th value
  EXPECT_DOUBLE_EQ(st.max_us, 200.0);
}

}  // namespace
}  // namespace hoclbf::sim
