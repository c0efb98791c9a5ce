// Example 1 (docs/method.md §7) through the full program: the first input against the closed
// form u = (2x + 2)², and a closed loop against x(t) = x₀e^{−10t}.
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "hoclbf/models/example1.hpp"

namespace {

namespace ex = hoclbf::models::example1;
using hoclbf::control::is_solved;

TEST(Example1Program, FirstInputMatchesClosedForm) {
  auto ctrl = ex::make_controller();
  const auto& r = ctrl.step(0.0, ex::initial_state());
  ASSERT_TRUE(is_solved(r.status)) << r.message;
  EXPECT_NEAR(r.u(0), 16.0, 1e-6);
  EXPECT_NEAR(r.u(1), 16.0, 1e-6);
  EXPECT_NEAR(r.atoms(0), 4.0, 1e-6);  // t = √u at the optimum (hypograph active)
  EXPECT_NEAR(r.clf_value(0), 2.0, 1e-15);
}

TEST(Example1Program, InputMatchesClosedFormAtAnotherState) {
  // Symmetric state x = (a, a): min ‖u‖² splits the CLF row evenly, uᵢ = (2a + 2)².
  auto ctrl = ex::make_controller();
  const double a = -0.3;
  const auto& r = ctrl.step(0.0, Eigen::VectorXd::Constant(2, a));
  ASSERT_TRUE(is_solved(r.status)) << r.message;
  EXPECT_NEAR(r.u(0), (2 * a + 2) * (2 * a + 2), 1e-6);
  EXPECT_NEAR(r.u(1), (2 * a + 2) * (2 * a + 2), 1e-6);
}

TEST(Example1Program, ClosedLoopFollowsExponentialDecay) {
  // Zero-order hold at dt = 1e-4 with one RK4 step per control step; the ZOH error is about
  // 2.5·dt (the held √u lags the feedback), well inside the 1e-3 tolerance.
  auto ctrl = ex::make_controller();
  const auto sys = ex::make_system();
  Eigen::VectorXd x = ex::initial_state();
  const double dt = 1e-4;
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * dt;
    const auto& r = ctrl.step(t, x);
    ASSERT_TRUE(is_solved(r.status)) << "t=" << t << " " << r.message;
    const Eigen::VectorXd u = r.u.cwiseMax(0.0);
    auto F = [&](const Eigen::VectorXd& y) { return sys.dynamics(y, u); };
    const Eigen::VectorXd k1 = F(x), k2 = F(x + 0.5 * dt * k1), k3 = F(x + 0.5 * dt * k2),
                          k4 = F(x + dt * k3);
    x += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    const double expected = std::exp(-10.0 * (t + dt));
    worst = std::max(worst, (x.array() - expected).abs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(x(0), std::exp(-5.0), 1e-3);
}

TEST(Example1Program, StepAllocatesNothingAfterSetup) {
  auto ctrl = ex::make_controller();
  ctrl.step(0.0, ex::initial_state());  // warm: first solve may touch lazily sized buffers
  Eigen::VectorXd x = ex::initial_state();
  hoclbf::testing::AllocationCounter counter;
  for (int k = 0; k < 10; ++k) {
    x(0) = 1.0 - 0.05 * k;
    ctrl.step(0.01 * k, x);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
