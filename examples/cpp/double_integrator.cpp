// A controller in a plain loop: the double integrator ṗ = v, v̇ = u with |u| ≤ 1 starts at p = 0
// moving at v = 1 and is driven towards p = 2, behind a wall at p = 1 that it must not cross.
// Prints t,p,v,u,h as CSV; exits 1 unless the barrier h = 1 − p stayed ≥ 0 at every step and
// the state came to rest at the wall.
#include <cmath>
#include <cstdio>
#include <hoclbf/control/controller.hpp>

using namespace hoclbf::control;

int main() {
  // ẋ = f(x) + B(x)u, x = (p, v), written once for any scalar type (derivatives are automatic;
  // 0.0 * x(1) is a zero of that type).
  auto f = [](const auto& x, auto& out) { out << x(1), 0.0 * x(1); };  // f(x) = (v, 0)
  auto B = [](const auto&, auto& out) { out << 0.0, 1.0; };            // B(x) = (0, 1)ᵀ
  System sys(2, 1, /*atoms*/ {}, f, B);

  ClfSpec clf;  // V = ½(p − 2)²; relative degree 2: u first appears in V̈
  clf.name = "position";
  clf.relative_degree = 2;
  clf.group_dim = 1;
  clf.group = VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, 2.0);

  CbfSpec wall;  // h = 1 − p ≥ 0, relative degree 2: the row is ḧ + p̃₁ḣ + p̃₂h ≥ 0
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  // Fixed p̃ = (2, 1): ḧ + 2ḣ + h = (d/dt + 1)²h ≥ 0 has a double real root, so h stays ≥ 0 from
  // any start with h ≥ 0 and ḣ + h ≥ 0 (here 1 − 1 = 0). Mode::Base keeps p̃ and the CLF rate
  // fixed instead of optimising them (docs/control.md §4).
  wall.p_fixed_k = {2.0, 1.0};
  ControllerSettings settings;
  settings.mode = Mode::Base;

  InputLimits limits;
  limits.box(0, -1.0, 1.0);  // rows "u0_min" and "u0_max"

  Eigen::VectorXd x(2);
  x << 0.0, 1.0;
  Controller ctrl(sys, {clf}, {wall}, limits, settings, x);  // all allocation happens here

  const double dt = 0.01;  // control period; u is held constant over each period
  bool safe = true;
  std::printf("t,p,v,u,h\n");
  for (int k = 0; k <= 1000; ++k) {
    const StepResult& r = ctrl.step(k * dt, x);  // allocation-free, never throws
    if (!is_solved(r.status)) {                  // e.g. "infeasible: wall HOCBF vs u0_min"
      std::fprintf(stderr, "step %d: %.*s\n", k, int(r.message.size()), r.message.data());
      return 1;
    }
    safe = safe && 1.0 - x(0) >= 0.0;
    std::printf("%.2f,%.6f,%.6f,%.6f,%.3g\n", k * dt, x(0), x(1), r.u(0), 1.0 - x(0));
    // The plant: one classical Runge–Kutta step of the same model under the held input u.
    const Eigen::VectorXd& u = r.u;
    Eigen::VectorXd k1 = sys.dynamics(x, u), k2 = sys.dynamics(x + dt / 2 * k1, u);
    Eigen::VectorXd k3 = sys.dynamics(x + dt / 2 * k2, u), k4 = sys.dynamics(x + dt * k3, u);
    x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const bool at_wall = x(0) <= 1.0 && x(0) > 1.0 - 1e-3 && std::abs(x(1)) < 1e-3;
  std::fprintf(stderr, "h >= 0 at every step: %s; final p = %.6f, v = %.6f\n", safe ? "yes" : "NO",
               x(0), x(1));
  return safe && at_wall ? 0 : 1;
}
