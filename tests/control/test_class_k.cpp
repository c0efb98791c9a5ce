// Nonlinear first class-K functions (CbfSpec::alpha1, control::braking_class_k; docs/method.md
// §3): the braking function against its closed form, and a double integrator closing on a
// wall, where the exact braking bound v ≤ √(2·a_max·d) says which starts can stop in time;
// the optional second class-K function (CbfSpec::alpha2) against the row's closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <hoclbf/control/controller.hpp>

#include "allocation_counter.hpp"

namespace {

using namespace hoclbf::control;

TEST(BrakingClassK, ValueSlopeAndBrakingProductMatchTheClosedForm) {
  const double a = 3.0, l0 = 2.0, h0 = 2.0 * a / (l0 * l0);
  const ClassK alpha = braking_class_k(a, l0);
  double v = 1.0, s = 0.0;
  alpha.evaluate(0.0, v, s);
  EXPECT_EQ(v, 0.0);
  EXPECT_NEAR(s, l0, 1e-12);  // linear near the boundary
  for (double h : {0.01, 0.5, 2.0, 40.0}) {
    alpha.evaluate(h, v, s);
    EXPECT_NEAR(v, std::sqrt(2.0 * a) * h / std::sqrt(h + h0), 1e-12) << h;
    double vp = 0.0, vm = 0.0, dummy = 0.0;  // the AD slope against a central difference
    alpha.evaluate(h + 1e-6, vp, dummy);
    alpha.evaluate(h - 1e-6, vm, dummy);
    EXPECT_NEAR(s, (vp - vm) / 2e-6, 1e-6) << h;
    // On the boundary ψ₁ = 0 the row asks for ḧ ≥ αα' = ā(h² + 2hh₀)/(h + h₀)² ≤ ā.
    EXPECT_NEAR(v * s, a * (h * h + 2.0 * h * h0) / ((h + h0) * (h + h0)), 1e-12) << h;
    EXPECT_LE(v * s, a);
  }
  alpha.evaluate(1e6, v, s);
  EXPECT_NEAR(v / std::sqrt(2.0 * a * 1e6), 1.0, 1e-5);  // → √(2āh) far from the boundary
  alpha.evaluate(-0.5, v, s);
  EXPECT_NEAR(v, -0.5 * l0, 1e-12);  // extended: linear below 0
  EXPECT_NEAR(s, l0, 1e-12);
}

TEST(BrakingClassK, BadParametersAreSetupErrors) {
  EXPECT_THROW(braking_class_k(0.0, 1.0), SetupError);
  EXPECT_THROW(braking_class_k(1.0, -1.0), SetupError);
  EXPECT_THROW(braking_class_k(std::nan(""), 1.0), SetupError);
}

// ṗ = v, v̇ = u, |u| ≤ a_max, pushed by a CLF towards p = 2 behind the wall h = 1 − p ≥ 0.
// ḧ = −u, so the largest braking of h is a_max and from h = d, ḣ = −c the wall can be kept
// exactly when c ≤ √(2·a_max·d).
constexpr double kAmax = 1.0;

struct WallRun {
  bool every_step_solved = true;
  int first_unsolved = -1;
  StepStatus first_status = StepStatus::Solved;
  double h_min = 1e9;
};

Controller wall_controller(double braking, double linear_rate, double v0) {
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };
  System sys(2, 1, {}, f, B);
  ClfSpec clf;
  clf.name = "position";
  clf.relative_degree = 2;
  clf.group_dim = 1;
  clf.group = VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, 2.0);
  CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  wall.alpha1 = braking_class_k(braking, linear_rate);
  wall.hoclbf.p_min_k = {0.01};
  wall.hoclbf.p_max_k = {3.0};
  wall.hoclbf.invariance_row = true;  // ψ₁ ≥ 0: a start outside the set is infeasible
  Eigen::VectorXd x0(2);
  x0 << 0.0, v0;
  return Controller(sys, {clf}, {wall}, InputLimits{}.box(0, -kAmax, kAmax), ControllerSettings{},
                    x0);
}

// The exact flow of the double integrator under the held u, with h checked at the step and at
// the interval's interior minimum (h is quadratic in t).
WallRun fly(Controller& ctrl, double v0, double dt, int steps) {
  WallRun out;
  Eigen::VectorXd x(2);
  x << 0.0, v0;
  for (int k = 0; k < steps; ++k) {
    const StepResult& r = ctrl.step(k * dt, x);
    if (!is_solved(r.status) && out.every_step_solved) {
      out.every_step_solved = false;
      out.first_unsolved = k;
      out.first_status = r.status;
    }
    const double u = r.u(0), p = x(0), v = x(1);
    out.h_min = std::min(out.h_min, 1.0 - p);
    const double t_stop = u != 0.0 ? -v / u : -1.0;  // ṗ = 0 inside the interval
    if (t_stop > 0.0 && t_stop < dt)
      out.h_min = std::min(out.h_min, 1.0 - (p + v * t_stop + 0.5 * u * t_stop * t_stop));
    x << p + v * dt + 0.5 * u * dt * dt, v + u * dt;
    out.h_min = std::min(out.h_min, 1.0 - x(0));
  }
  return out;
}

TEST(BrakingClassK, DoubleIntegratorStartWithinTheBrakingBoundIsFeasibleAndStaysSafe) {
  // ā = 0.9·a_max leaves the zero-order hold its margin; λ₀ = 20 makes h₀ = 2ā/λ₀² small, so
  // the invariant set ψ₁ ≥ 0 (c ≤ α(d)) reaches 94 % of the exact bound √(2·a_max·d) = √2.
  const double braking = 0.9 * kAmax, exact = std::sqrt(2.0 * kAmax * 1.0);
  double a1 = 0.0, s1 = 0.0;
  braking_class_k(braking, 20.0).evaluate(1.0, a1, s1);
  ASSERT_GT(a1, 0.94 * exact);
  const double v0 = 0.94 * exact;  // closing at 94 % of the exact bound
  Controller ctrl = wall_controller(braking, 20.0, v0);
  const WallRun r = fly(ctrl, v0, 1e-3, 4000);
  EXPECT_TRUE(r.every_step_solved)
      << "first unsolved step " << r.first_unsolved << ": " << to_string(r.first_status);
  EXPECT_GE(r.h_min, 0.0);
  EXPECT_LT(r.h_min, 0.05);  // it does approach the wall (the CLF pushes it to p = 2)
}

TEST(BrakingClassK, DoubleIntegratorStartBeyondTheBrakingBoundIsInfeasibleAtTheStart) {
  // c = 1.02·√(2·a_max·d): no input stops it before the wall, and ψ₁ < 0 says so at t = 0.
  const double v0 = 1.02 * std::sqrt(2.0 * kAmax);
  Controller ctrl = wall_controller(0.9 * kAmax, 20.0, v0);
  Eigen::VectorXd x(2);
  x << 0.0, v0;
  const StepResult& r = ctrl.step(0.0, x);
  EXPECT_EQ(r.status, StepStatus::Infeasible);
  EXPECT_NE(r.message.find("wall HOCBF invariance"), std::string_view::npos) << r.message;
}

TEST(BrakingClassK, LinearHocbfWithRealRootsIsInfeasibleWhereTheBrakingOneIsNot) {
  // The best a linear pair with real roots can do from (d, c) is ḧ ≥ c²/d (double root
  // λ = c/d), here 0.94²·2 = 1.77 > a_max: even p̃ = (2c/d, c²/d²) exactly is infeasible.
  const double v0 = 0.94 * std::sqrt(2.0 * kAmax), lam = v0 / 1.0;
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };
  CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  wall.base.p_fixed_k = {2.0 * lam, lam * lam};
  ControllerSettings settings;
  settings.mode = Mode::Base;
  Eigen::VectorXd x(2);
  x << 0.0, v0;
  Controller ctrl(System(2, 1, {}, f, B), {}, {wall}, InputLimits{}.box(0, -kAmax, kAmax), settings,
                  x);
  EXPECT_EQ(ctrl.step(0.0, x).status, StepStatus::Infeasible);
}

TEST(BrakingClassK, ProgramHasOneCoefficientAndStepsWithoutAllocating) {
  Controller ctrl = wall_controller(0.9, 20.0, 0.5);
  EXPECT_EQ(ctrl.layout().variable_names[ctrl.layout().p_offset], "p[wall][1]");
  EXPECT_EQ(ctrl.result().p.size(), 1);
  Eigen::VectorXd x(2);
  x << 0.0, 0.5;
  ctrl.step(0.0, x);
  hoclbf::testing::AllocationCounter counter;
  for (int k = 1; k < 50; ++k) ctrl.step(k * 0.01, x);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(is_solved(ctrl.result().status)) << ctrl.result().message;
}

// The wall of the double integrator with no CLF and the input pulled to u = +1 (‖u − 1‖², no
// effort term), so the row ḧ + α₁'(h)ḣ + p̃α₂(ψ₁) ≥ 0 with ḧ = −u, ḣ = −v caps the input at
// u = −α₁'(h)v + p_max·α₂(ψ₁), ψ₁ = −v + α₁(h) (the reward drives p̃ to p_max).
double capped_input(const ClassK& alpha2, double v0) {
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };
  CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  wall.alpha1 = braking_class_k(0.9, 20.0);
  wall.alpha2 = alpha2;
  wall.hoclbf.p_min_k = {0.01};
  wall.hoclbf.p_max_k = {3.0};
  wall.hoclbf.invariance_row = true;
  ControllerSettings settings;
  settings.H = Eigen::MatrixXd::Zero(1, 1);
  settings.W = Eigen::MatrixXd::Identity(1, 1);
  settings.u_ref = Eigen::VectorXd::Constant(1, 1.0);
  Eigen::VectorXd x(2);
  x << 0.0, v0;
  Controller ctrl(System(2, 1, {}, f, B), {}, {wall}, InputLimits{}.box(0, -kAmax, kAmax), settings,
                  x);
  const StepResult& r = ctrl.step(0.0, x);
  EXPECT_TRUE(is_solved(r.status)) << r.message;
  return r.u(0);
}

TEST(SecondClassK, RowCapsTheInputAtTheDecayTermOfAlpha2) {
  const double v0 = 1.2, psi_s = 0.1;
  double a1 = 0.0, s1 = 0.0;
  braking_class_k(0.9, 20.0).evaluate(1.0, a1, s1);
  const double psi1 = a1 - v0;
  ASSERT_GT(psi1, 0.0);  // inside the invariant set
  const double cap_linear = -s1 * v0 + 3.0 * psi1;
  const double cap_quadratic = -s1 * v0 + 3.0 * (psi1 + psi1 * psi1 / psi_s);
  ASSERT_LT(cap_quadratic, kAmax);  // the row, not the input box, is what binds
  ASSERT_GT(cap_quadratic - cap_linear, 0.1);
  EXPECT_NEAR(capped_input(ClassK{}, v0), cap_linear, 1e-5);
  // Extended: linear below 0, like the rocket's (models::rocket_cbfs).
  const ClassK quadratic(
      [psi_s](const hoclbf::math::Dual<double>& y) -> hoclbf::math::Dual<double> {
        if (y.v < 0.0) return y;
        return y + y * y / psi_s;
      });
  EXPECT_NEAR(capped_input(quadratic, v0), cap_quadratic, 1e-5);
}

TEST(SecondClassK, SpecErrorsNameTheField) {
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2);
  CbfSpec c;
  c.name = "wall";
  c.relative_degree = 2;
  c.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  c.alpha2 = ClassK([](const auto& y) { return 2.0 * y; });
  auto build = [&] {
    return Controller(System(2, 1, {}, f, B), {}, {c}, InputLimits{}, ControllerSettings{}, x0);
  };
  try {
    build();
    FAIL() << "no SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("alpha2 needs alpha1"), std::string::npos) << e.what();
  }
  c.alpha1 = braking_class_k(1.0, 1.0);
  c.alpha2 = ClassK([](const auto& y) { return y + 1.0; });  // α₂(0) ≠ 0: not class-K
  EXPECT_THROW(build(), SetupError);
  c.alpha2 = ClassK([](const auto& y) { return -y; });  // decreasing
  EXPECT_THROW(build(), SetupError);
}

TEST(BrakingClassK, SpecErrorsNameTheField) {
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2);
  auto build = [&](CbfSpec c) {
    return Controller(System(2, 1, {}, f, B), {}, {std::move(c)}, InputLimits{},
                      ControllerSettings{}, x0);
  };
  CbfSpec c;
  c.name = "wall";
  c.relative_degree = 2;
  c.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  c.alpha1 = braking_class_k(1.0, 1.0);
  c.hoclbf.p_min_k = {0.1, 0.1};  // two coefficients, but alpha1 leaves one
  try {
    build(c);
    FAIL() << "no SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("p_min_k has size 2, expected 1"), std::string::npos)
        << e.what();
  }
  c.hoclbf.p_min_k.clear();
  c.alpha1 = ClassK([](const auto& h) { return h + 1.0; });  // α(0) ≠ 0: not class-K
  EXPECT_THROW(build(c), SetupError);
  c.alpha1 = ClassK([](const auto& h) { return -h; });  // decreasing
  EXPECT_THROW(build(c), SetupError);
  CbfSpec first = c;
  first.relative_degree = 1;
  first.alpha1 = braking_class_k(1.0, 1.0);
  first.h = ScalarField([](const auto& x) { return 1.0 - x(1); });
  EXPECT_THROW(build(first), SetupError);
}

}  // namespace
