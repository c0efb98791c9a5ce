// The per-step programs of two small systems a new user would write, built through the
// controller and stepped over many states (docs/conic.md §Design choices, the SOC-row test of
// skipped K₀ checks): every step must end `solved`, none at reduced accuracy.
//
//   * scalar ẋ = −x + x³ − 2x√u, V = ½x² (rate 1, hard), u ≥ 0: 2 variables (u, √u), an
//     orthant of 3 and an SOC of 3. Closed form (rows of test_conic_accuracy.cpp): the optimal
//     u is ((2x² − 1)/4)² for x² > 1/2.
//   * a planar double integrator under gravity with ‖u‖ ≤ 3, a position CLF (degree 2) and a
//     disc obstacle HOCBF (degree 2, p̃ fixed): 3 variables (u, δ), an orthant of 2, an SOC of 3.
// On the dense backend (Automatic's pick) half of the scalar states and 1–2 % of the lander
// states ended almost_solved before that test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "hoclbf/control/controller.hpp"

namespace {

using namespace hoclbf;

control::Controller scalar_controller() {
  control::System sys(
      1, 1, {control::Atom::sqrt("sqrt_u", 0)},
      [](const auto& x, auto& f) { f(0) = -x(0) + x(0) * x(0) * x(0); },
      [](const auto& x, auto& B) {
        B.setZero();
        B(0, 1) = -2.0 * x(0);
      });
  control::ClfSpec clf;
  clf.name = std::string("V");
  clf.relative_degree = 1;
  clf.group_dim = 1;
  clf.group = control::VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Zero(1);
  clf.relaxed = false;
  clf.base.rate_fixed = 1.0;
  control::InputLimits lim;
  lim.box(0, 0.0, std::numeric_limits<double>::infinity());
  control::ControllerSettings cs;
  cs.mode = control::Mode::Base;
  return control::Controller(sys, {clf}, {}, lim, cs, Eigen::VectorXd::Constant(1, 1.0));
}

control::Controller lander_controller() {
  control::System sys(
      4, 2, {},
      [](const auto& x, auto& f) {
        f(0) = x(2);
        f(1) = x(3);
        f(2) = 0.0 * x(0);
        f(3) = -1.0 + 0.0 * x(0);
      },
      [](const auto&, auto& B) {
        B.setZero();
        B(2, 0) = 1.0;
        B(3, 1) = 1.0;
      });
  control::ClfSpec clf;
  clf.name = std::string("position");
  clf.relative_degree = 2;
  clf.group_dim = 2;
  clf.group = control::VectorField([](const auto& x, auto& s) {
    s(0) = x(0);
    s(1) = x(1);
  });
  clf.target = Eigen::VectorXd::Zero(2);
  control::CbfSpec cbf;
  cbf.name = std::string("obstacle");
  cbf.relative_degree = 2;
  cbf.h = control::ScalarField([](const auto& x) {
    return (x(0) - 1.0) * (x(0) - 1.0) + (x(1) - 2.0) * (x(1) - 2.0) - 0.25;
  });
  cbf.base.p_fixed_k = {2.0, 1.0};
  control::InputLimits lim;
  control::ConeInputLimit c;
  c.name = "u_max";
  c.G = Eigen::MatrixXd::Identity(2, 2);
  c.g = Eigen::VectorXd::Zero(2);
  c.c = Eigen::RowVectorXd::Zero(2);
  c.d = 3.0;
  lim.cones.push_back(c);
  control::ControllerSettings cs;
  cs.mode = control::Mode::Base;
  Eigen::VectorXd x0(4);
  x0 << 2.0, 4.0, 0.0, 0.0;
  return control::Controller(sys, {clf}, {cbf}, lim, cs, x0);
}

TEST(TinyPrograms, ScalarClfProgramSolvesAtEveryState) {
  control::Controller ctrl = scalar_controller();
  int failed = 0;
  std::ostringstream report;
  for (int k = 0; k < 400; ++k) {
    const double x = 0.05 + 2.95 * k / 399.0;
    const auto& r = ctrl.step(0.0, Eigen::VectorXd::Constant(1, x));
    const double v = std::max(0.0, (2.0 * x * x - 1.0) / 4.0);
    const double u = v * v;
    // The gap tolerance 1e-8 on the objective u² allows u to be off by up to 1e-4 where u is
    // (near) 0; the test allows that much everywhere.
    const double tol = 1e-6 * std::max(1.0, u) + 1e-4;
    if (r.solver_status != conic::Status::Solved || !(std::abs(r.u(0) - u) <= tol)) {
      if (++failed <= 10)
        report << "\n  x = " << x << ": " << conic::to_string(r.solver_status) << ", u " << r.u(0)
               << " vs " << u;
    }
  }
  EXPECT_EQ(failed, 0) << report.str();
}

TEST(TinyPrograms, PlanarLanderProgramSolvesAtEveryState) {
  control::Controller ctrl = lander_controller();
  std::mt19937_64 g(1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int failed = 0;
  std::ostringstream report;
  for (int k = 0; k < 2000; ++k) {
    Eigen::VectorXd x(4);
    do {
      x << 1.0 + 2.5 * U(g), 2.0 + 2.5 * U(g), 1.5 * U(g), 1.5 * U(g);
    } while ((x(0) - 1.0) * (x(0) - 1.0) + (x(1) - 2.0) * (x(1) - 2.0) < 0.3);
    const auto& r = ctrl.step(0.0, x);
    if (r.solver_status != conic::Status::Solved) {
      if (++failed <= 10)
        report << "\n  x = " << x.transpose() << ": " << conic::to_string(r.solver_status);
    }
  }
  EXPECT_EQ(failed, 0) << report.str();
}

}  // namespace
