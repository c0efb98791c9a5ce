// System → Controller → closed loop → CSV: the double integrator ṗ = v, v̇ = u with |u| ≤ 1
// starts at p = 0 moving at v = 1 and is driven towards p = 2, behind a wall at p = 1 that it
// must not cross. Prints run.csv (one row per control step) to stdout; exits 1 unless the
// barrier h = 1 − p held at every step and integrator sub-step and the state came to rest at
// the wall.
#include <cmath>
#include <cstdio>
#include <hoclbf/control/controller.hpp>
#include <hoclbf/io/run_output.hpp>
#include <hoclbf/sim/closed_loop.hpp>
#include <hoclbf/sim/controller_law.hpp>

using namespace hoclbf;
using namespace hoclbf::control;

int main() {
  // ẋ = f(x) + B(x)u, x = (p, v), written once for any scalar type (derivatives are automatic).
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
  wall.base.p_fixed_k = {2.0, 1.0};  // (d/dt + 1)²h ≥ 0: real roots, h stays ≥ 0
  ControllerSettings settings;
  settings.mode = Mode::Base;  // p̃ and the CLF rate fixed (Mode::Hoclbf optimises them)

  Eigen::VectorXd x0(2);
  x0 << 0.0, 1.0;
  Controller ctrl(sys, {clf}, {wall}, InputLimits{}.box(0, -1.0, 1.0), settings, x0);

  sim::PlantLayout names;  // the plant is the same System here (no model mismatch)
  names.state = {"p", "v"};
  names.input = {"u"};
  sim::SystemPlant plant(sys, names);
  sim::ControllerLaw law(std::move(ctrl));

  sim::LoopSettings loop_settings;
  loop_settings.dt = 0.01;  // u is held constant over each control period
  loop_settings.t_max = 10.0;
  sim::ClosedLoop loop;
  loop.setup(plant, law, loop_settings, x0);   // all allocation happens here
  const sim::RunSummary summary = loop.run();  // each step allocation-free, never throws

  std::fputs(io::run_csv(loop.layout(), loop.log()).c_str(), stdout);
  const double h_min = summary.safety[0].at_substeps.value;  // over every sub-step
  const Eigen::VectorXd& x = summary.final_state;
  std::fprintf(stderr, "%s; min h = %.3g; final p = %.6f, v = %.6f\n", summary.reason.c_str(),
               h_min, x(0), x(1));
  const bool at_wall = x(0) > 1.0 - 1e-3 && std::abs(x(1)) < 1e-3;
  return h_min >= 0.0 && at_wall ? 0 : 1;
}
