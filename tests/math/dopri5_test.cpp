// Adaptive Dormand–Prince 5(4) (docs/method.md §6) against closed-form solutions: tolerance
// met, every accepted sub-step reported, FSAL bookkeeping, allocation-free integration and
// status (not exceptions) on failure.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "allocation_counter.hpp"
#include "hoclbf/math/integrators.hpp"

namespace {

using hoclbf::math::Dopri5;
using hoclbf::math::Dopri5Settings;
using hoclbf::math::IntegratorStatus;
using Vec1 = Eigen::Matrix<double, 1, 1>;

Dopri5Settings tol(double rtol, double atol) {
  Dopri5Settings s;
  s.rtol = rtol;
  s.atol = atol;
  return s;
}

struct Decay {  // ẏ = −λy: y = y0 e^{−λt}
  double lambda = 1.5;
  template <class X>
  void operator()(double, const X& x, X& dx) const {
    dx = -lambda * x;
  }
};

struct Oscillator {  // ẍ = −ω²x: x = cos ωt, ẋ = −ω sin ωt
  double omega = 2.0;
  void operator()(double, const Eigen::Vector2d& x, Eigen::Vector2d& dx) const {
    dx << x(1), -omega * omega * x(0);
  }
};
Eigen::Vector2d oscillator_exact(double t, double omega = 2.0) {
  return {std::cos(omega * t), -omega * std::sin(omega * t)};
}

// ẏ = y², y(0) = 1: y = 1/(1 − t), singular at t = 1.
const auto riccati = [](double, const Vec1& y, Vec1& dy) { dy(0) = y(0) * y(0); };

// The local tolerance scale at the solution; global error should stay within a small
// multiple of it (error control is per step, so the bound is not strict for long horizons).
TEST(Dopri5, MeetsToleranceOnExponentialDecay) {
  for (double rt : {1e-4, 1e-6, 1e-8, 1e-10}) {
    Dopri5<Eigen::VectorXd> ode(1, tol(rt, 1e-14));
    Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 2.0);
    const auto r = ode.integrate(Decay{}, 0.0, 3.0, x);
    ASSERT_EQ(r.status, IntegratorStatus::Success);
    const double exact = 2.0 * std::exp(-1.5 * 3.0);
    EXPECT_LT(std::abs(x(0) - exact), 10.0 * rt * exact) << "rtol " << rt;
    EXPECT_EQ(r.t, 3.0);
  }
}

TEST(Dopri5, MeetsToleranceOnHarmonicOscillatorOverFivePeriods) {
  const double t1 = 5.0 * std::numbers::pi;  // five periods of ω = 2
  for (double atol : {1e-5, 1e-7, 1e-9}) {
    Dopri5<Eigen::Vector2d> ode(2, tol(0.0, atol));
    Eigen::Vector2d x(1.0, 0.0);
    const auto r = ode.integrate(Oscillator{}, 0.0, t1, x);
    ASSERT_EQ(r.status, IntegratorStatus::Success);
    // Global error after ~100–500 steps, each with local error ≤ atol (measured: 6–9 atol).
    EXPECT_LT((x - oscillator_exact(t1)).norm(), 20.0 * atol)
        << "atol " << atol << " steps " << r.accepted_steps;
  }
}

TEST(Dopri5, MeetsToleranceOnRiccatiApproachingSingularity) {
  for (double rt : {1e-6, 1e-9}) {
    Dopri5<Vec1> ode(1, tol(rt, 1e-12));
    Vec1 y;
    y << 1.0;
    const auto r = ode.integrate(riccati, 0.0, 0.95, y);
    ASSERT_EQ(r.status, IntegratorStatus::Success);
    const double exact = 1.0 / (1.0 - 0.95);
    EXPECT_LT(std::abs(y(0) - exact), 20.0 * rt * exact) << "rtol " << rt;
  }
}

TEST(Dopri5, TighterToleranceGivesSmallerErrorAndMoreSteps) {
  double prev_error = std::numeric_limits<double>::infinity();
  long prev_steps = 0;
  for (double rt : {1e-4, 1e-7, 1e-10}) {
    Dopri5<Vec1> ode(1, tol(rt, 1e-14));
    Vec1 y;
    y << 1.0;
    const auto r = ode.integrate(riccati, 0.0, 0.9, y);
    const double error = std::abs(y(0) - 10.0);
    EXPECT_LT(error, prev_error);
    EXPECT_GT(r.accepted_steps, prev_steps);
    prev_error = error;
    prev_steps = r.accepted_steps;
  }
}

TEST(Dopri5, ReportsEveryAcceptedSubStepWithAccurateStates) {
  Dopri5<Vec1> ode(1, tol(1e-9, 1e-12));
  Vec1 y;
  y << 1.0;
  std::vector<double> times;
  double worst = 0.0;
  const auto r = ode.integrate(riccati, 0.0, 0.9, y, [&](double t, const Vec1& ys) {
    times.push_back(t);
    const double exact = 1.0 / (1.0 - t);
    worst = std::max(worst, std::abs(ys(0) - exact) / exact);
  });
  ASSERT_EQ(r.status, IntegratorStatus::Success);
  ASSERT_EQ(static_cast<long>(times.size()), r.accepted_steps);
  EXPECT_GT(times.size(), 5u);  // a nontrivial trajectory needs several sub-steps
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
  EXPECT_EQ(times.back(), 0.9);
  EXPECT_LT(worst, 1e-8);
}

TEST(Dopri5, StepSizeGrowsWhereSolutionIsSmooth) {
  // Decay slows down, so later sub-steps must be longer than early ones.
  Dopri5<Vec1> ode(1, tol(1e-8, 1e-8));
  Vec1 y;
  y << 1.0;
  std::vector<double> times{0.0};
  ode.integrate(Decay{}, 0.0, 10.0, y, [&](double t, const Vec1&) { times.push_back(t); });
  ASSERT_GT(times.size(), 4u);
  const double first = times[1] - times[0];
  const double late = times[times.size() - 2] - times[times.size() - 3];
  EXPECT_GT(late, 2.0 * first);
}

TEST(Dopri5, CountsSixRhsEvaluationsPerAttemptThanksToFsal) {
  Dopri5Settings s = tol(1e-8, 1e-10);
  s.h_initial = 0.05;  // fixed first step: no starting-step evaluation
  Dopri5<Eigen::Vector2d> ode(2, s);
  Eigen::Vector2d x(1.0, 0.0);
  int rhs_calls = 0;
  const auto counted = [&](double t, const Eigen::Vector2d& xs, Eigen::Vector2d& dx) {
    ++rhs_calls;
    Oscillator{}(t, xs, dx);
  };
  const auto r = ode.integrate(counted, 0.0, 2.0, x);
  EXPECT_EQ(r.rhs_evaluations, rhs_calls);
  EXPECT_EQ(r.rhs_evaluations, 1 + 6 * (r.accepted_steps + r.rejected_steps));
}

TEST(Dopri5, RejectsStepsWhenInitialStepIsTooLarge) {
  Dopri5Settings s = tol(1e-10, 1e-12);
  s.h_initial = 1.0;  // far beyond what 1e-10 allows on an ω = 2 oscillator
  Dopri5<Eigen::Vector2d> ode(2, s);
  Eigen::Vector2d x(1.0, 0.0);
  const auto r = ode.integrate(Oscillator{}, 0.0, 1.0, x);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  EXPECT_GT(r.rejected_steps, 0);
  EXPECT_LT((x - oscillator_exact(1.0)).norm(), 1e-8);
}

TEST(Dopri5, ChunkedIntegrationMatchesSingleCall) {
  // The closed loop calls integrate() once per control period; the carried-over step size
  // must not spoil accuracy.
  Dopri5<Eigen::Vector2d> ode(2, tol(1e-9, 1e-11));
  Eigen::Vector2d x(1.0, 0.0);
  for (int k = 0; k < 50; ++k) {
    const auto r = ode.integrate(Oscillator{}, 0.02 * k, 0.02 * (k + 1), x);
    ASSERT_EQ(r.status, IntegratorStatus::Success);
  }
  EXPECT_GT(ode.next_step(), 0.0);
  EXPECT_LT((x - oscillator_exact(1.0)).norm(), 1e-8);
}

TEST(Dopri5, HonoursMaximumStep) {
  Dopri5Settings s = tol(1e-3, 1e-3);
  s.h_max = 0.1;
  Dopri5<Vec1> ode(1, s);
  Vec1 y;
  y << 1.0;
  std::vector<double> times{0.0};
  ode.integrate(Decay{}, 0.0, 2.0, y, [&](double t, const Vec1&) { times.push_back(t); });
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_LE(times[i] - times[i - 1], 0.1 + 1e-15);
  EXPECT_GE(times.size(), 21u);
}

TEST(Dopri5, IntegrateAllocatesNothingWithDynamicState) {
  Dopri5<Eigen::VectorXd> ode(3, tol(1e-8, 1e-10));
  Eigen::VectorXd x = Eigen::VectorXd::Ones(3);
  int calls = 0;
  hoclbf::testing::AllocationCounter counter;
  const auto r =
      ode.integrate(Decay{}, 0.0, 2.0, x, [&](double, const Eigen::VectorXd&) { ++calls; });
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  EXPECT_EQ(calls, r.accepted_steps);
}

TEST(Dopri5, IntegrateAllocatesNothingWithFixedState) {
  Dopri5<Eigen::Vector2d> ode(2, tol(1e-8, 1e-10));
  Eigen::Vector2d x(1.0, 0.0);
  hoclbf::testing::AllocationCounter counter;
  const auto r = ode.integrate(Oscillator{}, 0.0, 2.0, x);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
}

TEST(Dopri5, BlowUpEndsWithStatusAndFiniteStateBeforeSingularity) {
  // ẏ = y² is singular at t = 1: the controller shrinks h until h_min and stops there, at
  // the numerical blow-up time (within the global error of t = 1), without throwing.
  Dopri5<Vec1> ode(1, tol(1e-8, 1e-10));
  Vec1 y;
  y << 1.0;
  const auto r = ode.integrate(riccati, 0.0, 2.0, y);
  EXPECT_EQ(r.status, IntegratorStatus::StepSizeTooSmall) << hoclbf::math::to_string(r.status);
  EXPECT_TRUE(y.allFinite());
  EXPECT_NEAR(r.t, 1.0, 1e-6);
  EXPECT_GT(y(0), 1e6);
}

TEST(Dopri5, NonFiniteRhsAtStartReturnsStatus) {
  Dopri5<Vec1> ode(1);
  Vec1 y;
  y << 1.0;
  const auto bad = [](double, const Vec1&, Vec1& dy) {
    dy(0) = std::numeric_limits<double>::quiet_NaN();
  };
  const auto r = ode.integrate(bad, 0.0, 1.0, y);
  EXPECT_EQ(r.status, IntegratorStatus::NonFiniteState);
  EXPECT_EQ(y(0), 1.0);
}

TEST(Dopri5, NonFiniteInitialStateReturnsStatus) {
  Dopri5<Vec1> ode(1);
  Vec1 y;
  y << std::numeric_limits<double>::infinity();
  EXPECT_EQ(ode.integrate(Decay{}, 0.0, 1.0, y).status, IntegratorStatus::NonFiniteState);
}

TEST(Dopri5, NonFiniteTrialStageShrinksStepAndRecovers) {
  // The rhs is NaN beyond |y| > 3 only at trial points a long step would reach; a shorter
  // step stays inside, so the integration must succeed with rejected attempts.
  Dopri5Settings s = tol(1e-6, 1e-9);
  s.h_initial = 2.0;
  Dopri5<Vec1> ode(1, s);
  Vec1 y;
  y << 1.0;
  const auto growth = [](double, const Vec1& ys, Vec1& dy) {
    dy(0) = ys(0) > 3.0 ? std::numeric_limits<double>::quiet_NaN() : ys(0);
  };
  const auto r = ode.integrate(growth, 0.0, 1.0, y);  // e¹ = 2.718 < 3 stays valid
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  EXPECT_GT(r.rejected_steps, 0);
  EXPECT_NEAR(y(0), std::exp(1.0), 1e-5);
}

TEST(Dopri5, MaxStepsLimitReturnsStatus) {
  Dopri5Settings s = tol(1e-12, 1e-12);
  s.max_steps = 5;
  Dopri5<Eigen::Vector2d> ode(2, s);
  Eigen::Vector2d x(1.0, 0.0);
  const auto r = ode.integrate(Oscillator{}, 0.0, 10.0, x);
  EXPECT_EQ(r.status, IntegratorStatus::MaxStepsExceeded);
  EXPECT_LT(r.t, 10.0);
  EXPECT_TRUE(x.allFinite());
}

TEST(Dopri5, ObserverReturningFalseStopsAtThatSubStep) {
  Dopri5<Eigen::Vector2d> ode(2, tol(1e-8, 1e-10));
  Eigen::Vector2d x(1.0, 0.0);
  // Stop at the first sub-step where x₁ < 0 (a "ground contact" style event).
  const auto r = ode.integrate(Oscillator{}, 0.0, 5.0, x,
                               [](double, const Eigen::Vector2d& xs) { return xs(0) >= 0.0; });
  EXPECT_EQ(r.status, IntegratorStatus::StoppedByObserver);
  EXPECT_LT(x(0), 0.0);
  EXPECT_GT(r.t, std::numbers::pi / 4);  // first zero of cos 2t
  EXPECT_LT(r.t, 1.2);
}

TEST(Dopri5, BackwardSpanOrWrongSizeIsInvalidArgument) {
  Dopri5<Eigen::VectorXd> ode(2);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(2), wrong = Eigen::VectorXd::Ones(3);
  EXPECT_EQ(ode.integrate(Decay{}, 1.0, 0.0, x).status, IntegratorStatus::InvalidArgument);
  EXPECT_EQ(ode.integrate(Decay{}, 0.0, 1.0, wrong).status, IntegratorStatus::InvalidArgument);
}

TEST(IntegratorStatus, EveryStatusHasADistinctName) {
  using S = IntegratorStatus;
  const std::vector<S> all{S::Success,          S::NonFiniteState,  S::StepSizeTooSmall,
                           S::MaxStepsExceeded, S::InvalidArgument, S::StoppedByObserver};
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j)
      EXPECT_STRNE(hoclbf::math::to_string(all[i]), hoclbf::math::to_string(all[j]));
}

}  // namespace
