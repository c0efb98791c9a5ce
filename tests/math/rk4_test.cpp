// Fixed-step RK4 (docs/method.md §6 propagation) against closed-form solutions: the observed
// order of accuracy, step bookkeeping, allocation-free stepping and non-finite handling.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "allocation_counter.hpp"
#include "hoclbf/math/integrators.hpp"

namespace {

using hoclbf::math::IntegratorStatus;
using hoclbf::math::Rk4;

// ẏ = −y, y(0) = 1: y(t) = e^{−t}.
struct Decay {
  template <class X>
  void operator()(double, const X& x, X& dx) const {
    dx = -x;
  }
};

// ẍ = −ω²x as a 2-D system: x(t) = cos ωt, ẋ = −ω sin ωt.
struct Oscillator {
  double omega = 2.0;
  void operator()(double, const Eigen::Vector2d& x, Eigen::Vector2d& dx) const {
    dx << x(1), -omega * omega * x(0);
  }
};

template <class X, class Rhs, class Exact>
double global_error(Rhs rhs, X x0, double t1, double h, Exact exact) {
  Rk4<X> rk(x0.size());
  const auto r = rk.integrate(rhs, 0.0, t1, x0, h);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  return (x0 - exact(t1)).norm();
}

/// log2 of successive error ratios when halving h.
template <class X, class Rhs, class Exact>
std::vector<double> observed_orders(Rhs rhs, const X& x0, double t1, double h0, Exact exact) {
  std::vector<double> orders;
  double prev = global_error(rhs, x0, t1, h0, exact);
  for (int k = 1; k <= 3; ++k) {
    const double e = global_error(rhs, x0, t1, h0 / std::pow(2.0, k), exact);
    orders.push_back(std::log2(prev / e));
    prev = e;
  }
  return orders;
}

TEST(Rk4, ObservedOrderIsFourOnExponentialDecay) {
  Eigen::VectorXd x0(1);
  x0 << 1.0;
  const auto exact = [](double t) {
    Eigen::VectorXd y(1);
    y << std::exp(-t);
    return y;
  };
  for (double p : observed_orders(Decay{}, x0, 2.0, 0.2, exact)) {
    EXPECT_GT(p, 3.8);
    EXPECT_LT(p, 4.2);
  }
}

TEST(Rk4, ObservedOrderIsFourOnHarmonicOscillator) {
  const Oscillator osc;
  const auto exact = [&](double t) {
    return Eigen::Vector2d(std::cos(osc.omega * t), -osc.omega * std::sin(osc.omega * t));
  };
  for (double p : observed_orders(osc, Eigen::Vector2d(1.0, 0.0), 3.0, 0.1, exact)) {
    EXPECT_GT(p, 3.8);
    EXPECT_LT(p, 4.2);
  }
}

TEST(Rk4, SingleStepMatchesTaylorSeriesToFifthOrder) {
  // For ẏ = −y, one RK4 step is exactly the degree-4 Taylor polynomial of e^{−h}.
  Rk4<Eigen::Matrix<double, 1, 1>> rk;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const double h = 0.3;
  const auto r = rk.step(Decay{}, 0.0, x, h);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  EXPECT_NEAR(x(0), 1 - h + h * h / 2 - h * h * h / 6 + h * h * h * h / 24, 1e-16);
  EXPECT_EQ(r.rhs_evaluations, 4);
}

TEST(Rk4, IntegrateReportsEveryStepAndLandsOnEndTime) {
  Rk4<Eigen::Vector2d> rk;
  Eigen::Vector2d x(1.0, 0.0);
  std::vector<double> times;
  const auto r = rk.integrate(Oscillator{}, 0.5, 1.5, x, 0.3,
                              [&](double t, const Eigen::Vector2d&) { times.push_back(t); });
  EXPECT_EQ(r.status, IntegratorStatus::Success);
  ASSERT_EQ(times.size(), 4u);  // ceil(1.0 / 0.3) = 4 equal steps of 0.25
  EXPECT_EQ(r.accepted_steps, 4);
  EXPECT_EQ(r.rhs_evaluations, 16);
  EXPECT_DOUBLE_EQ(times[0], 0.75);
  EXPECT_EQ(times.back(), 1.5);
  EXPECT_EQ(r.t, 1.5);
  EXPECT_DOUBLE_EQ(r.last_step, 0.25);
}

TEST(Rk4, ExactMultipleOfStepDoesNotAddAStep) {
  Rk4<Eigen::Vector2d> rk;
  Eigen::Vector2d x(1.0, 0.0);
  const auto r = rk.integrate(Oscillator{}, 0.0, 1.0, x, 0.1);
  EXPECT_EQ(r.accepted_steps, 10);
}

TEST(Rk4, IntegrateAllocatesNothingWithDynamicState) {
  Rk4<Eigen::VectorXd> rk(3);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(3);
  hoclbf::testing::AllocationCounter counter;
  const auto r = rk.integrate(Decay{}, 0.0, 1.0, x, 0.01);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(r.status, IntegratorStatus::Success);
}

TEST(Rk4, IntegrateAllocatesNothingWithFixedState) {
  Rk4<Eigen::Vector2d> rk;
  Eigen::Vector2d x(1.0, 0.0);
  int calls = 0;
  hoclbf::testing::AllocationCounter counter;
  rk.integrate(Oscillator{}, 0.0, 1.0, x, 0.01, [&](double, const Eigen::Vector2d&) { ++calls; });
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(calls, 100);
}

TEST(Rk4, NonFiniteRhsReturnsStatusAndKeepsLastFiniteState) {
  // ẏ = y² from y(0) = 1 blows up at t = 1; with a fixed step the overflow shows as Inf/NaN.
  Rk4<Eigen::Matrix<double, 1, 1>> rk;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const auto riccati = [](double, const Eigen::Matrix<double, 1, 1>& y,
                          Eigen::Matrix<double, 1, 1>& dy) { dy(0) = y(0) * y(0); };
  const auto r = rk.integrate(riccati, 0.0, 3.0, x, 0.25);
  EXPECT_EQ(r.status, IntegratorStatus::NonFiniteState);
  EXPECT_TRUE(x.allFinite());
  EXPECT_LT(r.t, 3.0);
  EXPECT_EQ(r.rejected_steps, 1);
}

TEST(Rk4, NonFiniteInitialStateIsRejected) {
  Rk4<Eigen::Vector2d> rk;
  Eigen::Vector2d x(std::numeric_limits<double>::quiet_NaN(), 0.0);
  EXPECT_EQ(rk.integrate(Oscillator{}, 0.0, 1.0, x, 0.1).status, IntegratorStatus::NonFiniteState);
  EXPECT_EQ(rk.step(Oscillator{}, 0.0, x, 0.1).status, IntegratorStatus::NonFiniteState);
}

TEST(Rk4, WrongSizeOrBackwardSpanIsInvalidArgument) {
  Rk4<Eigen::VectorXd> rk(2);
  Eigen::VectorXd wrong = Eigen::VectorXd::Ones(3);
  EXPECT_EQ(rk.integrate(Decay{}, 0.0, 1.0, wrong, 0.1).status, IntegratorStatus::InvalidArgument);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(2);
  EXPECT_EQ(rk.integrate(Decay{}, 1.0, 0.0, x, 0.1).status, IntegratorStatus::InvalidArgument);
  EXPECT_EQ(rk.integrate(Decay{}, 0.0, 1.0, x, 0.0).status, IntegratorStatus::InvalidArgument);
  EXPECT_EQ(x, Eigen::VectorXd::Ones(2));
}

TEST(Rk4, ObserverReturningFalseStopsIntegration) {
  Rk4<Eigen::Vector2d> rk;
  Eigen::Vector2d x(1.0, 0.0);
  const auto r = rk.integrate(Oscillator{}, 0.0, 1.0, x, 0.1,
                              [](double t, const Eigen::Vector2d&) { return t < 0.45; });
  EXPECT_EQ(r.status, IntegratorStatus::StoppedByObserver);
  EXPECT_NEAR(r.t, 0.5, 1e-15);
  EXPECT_EQ(r.accepted_steps, 5);
}

}  // namespace
