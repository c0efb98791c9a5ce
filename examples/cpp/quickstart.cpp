// The README's example: ṗ = v, v̇ = u, |u| ≤ 1, driven to p = 2 behind a wall at p = 1.
#include <cstdio>
#include <hoclbf/control/controller.hpp>
#include <hoclbf/sim/closed_loop.hpp>
#include <hoclbf/sim/controller_law.hpp>
using namespace hoclbf;

int main() {
  control::System sys(  // f(x) and B(x), generic over the scalar: derivatives are automatic
      2, 1, {}, [](const auto& x, auto& f) { f << x(1), 0.0 * x(1); },
      [](const auto&, auto& B) { B << 0.0, 1.0; });
  control::ClfSpec clf{.name = "position", .relative_degree = 2, .group_dim = 1};
  clf.group = control::VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, 2.0);  // V = ½(p − 2)²
  control::CbfSpec wall{.name = "wall", .relative_degree = 2};
  wall.h = control::ScalarField([](const auto& x) { return 1.0 - x(0); });  // h = 1 − p ≥ 0
  wall.hoclbf.p_min_k = {2.0, 0.5};  // optimised p̃ kept where s² + p̃₁s + p̃₂ has real roots
  wall.hoclbf.p_max_k = {4.0, 1.0};
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2);
  sim::ControllerLaw law(
      control::Controller(sys, {clf}, {wall}, control::InputLimits{}.box(0, -1, 1), {}, x0));
  sim::SystemPlant plant(sys, sim::PlantLayout{.state = {"p", "v"}, .input = {"u"}});
  sim::ClosedLoop loop;
  loop.setup(plant, law, sim::LoopSettings{}, x0);  // dt = 0.01, t_max = 10
  const sim::RunSummary run = loop.run();           // each step allocation-free
  const double h_min = run.safety[0].at_substeps.value;
  std::printf("%s; p = %.4f, min h = %.3g\n", run.reason.c_str(), run.final_state(0), h_min);
  return h_min >= 0.0 ? 0 : 1;
}
