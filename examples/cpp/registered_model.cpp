// A model registered for scenario files: "cart" (p̈ = u/mass behind a wall at p = wall) read in
// two phases — the file's [model] and [controller] tables into a settings struct, the struct
// into the closed loop's parts — so a program can change the struct and rebuild, as
// `hoclbf sweep` does. Exits 1 unless both runs keep the wall HOCBF h = wall − p ≥ 0.
// The file bounds the optimised p̃ so that every admissible pair has real negative roots
// (docs/control.md §4): with the default bounds p̃ ∈ [0.1, 10]² the program lowers p̃₁ while
// the cart approaches and the cart crosses the wall.
#include <any>
#include <cstdio>
#include <hoclbf/io/scenario.hpp>
#include <hoclbf/io/scenario_controller.hpp>
#include <hoclbf/sim/closed_loop.hpp>
#include <hoclbf/sim/controller_law.hpp>

using namespace hoclbf;

struct CartSettings {
  double mass = 1.0, wall = 1.0;
  std::vector<control::ClfSpec> clfs;
  std::vector<control::CbfSpec> cbfs;
  control::ControllerSettings controller;
};

control::System cart(double mass) {  // ṗ = v, v̇ = u / mass
  return control::System(
      2, 1, {}, [](const auto& x, auto& f) { f << x(1), 0.0 * x(1); },
      [mass](const auto&, auto& B) { B << 0.0, 1.0 / mass; });
}

// Phase 1: file → settings. Every key is read with the TableReader: errors carry file:line: key.
std::any read_cart(io::ModelContext& ctx) {
  CartSettings s;
  s.mass = ctx.model.number("mass", s.mass, io::Check::Positive);
  s.wall = ctx.model.number("wall", s.wall, io::Check::Finite);
  control::ClfSpec clf;
  clf.name = "position";
  clf.relative_degree = 2;
  clf.group_dim = 1;
  clf.group = control::VectorField([](const auto& x, auto& out) { out(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, s.wall + 1.0);  // beyond the wall: it must hold
  control::CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  s.clfs = {clf};
  s.cbfs = {wall};
  io::read_controller_table(ctx.controller, s.clfs, s.cbfs, s.controller, 1);  // the grammar
  return s;
}

// Phase 2: settings → plant + control law.
sim::OwnedLoopParts build_cart(const std::any& any) {
  CartSettings s = std::any_cast<const CartSettings&>(any);
  const double wall = s.wall;
  s.cbfs[0].h = control::ScalarField([wall](const auto& x) { return wall - x(0); });
  control::Controller ctrl(cart(s.mass), s.clfs, s.cbfs, control::InputLimits{}.box(0, -1, 1),
                           s.controller, Eigen::VectorXd::Zero(2));
  sim::PlantLayout names;
  names.state = {"p", "v"};
  names.input = {"u"};
  sim::OwnedLoopParts parts;
  parts.plant = std::make_unique<sim::SystemPlant>(ctrl.system(), names);
  parts.law = std::make_unique<sim::ControllerLaw>(std::move(ctrl));
  return parts;
}

constexpr const char* kScenario = R"(
[scenario]
name = "cart_wall"
model = "cart"
[model]
mass = 2.0
wall = 1.0
[controller]
mode = "hoclbf"
[controller.cbf.wall]   # p1 in [2, 4], p2 in [0.5, 1]: p1min^2 >= 4 p2max, real roots
p_min = [2.0, 0.5]
p_max = [4.0, 1.0]
[initial]
p = 0.0
v = 0.5
[simulation]
dt = 0.01
t_max = 8.0
)";

double run_and_report(io::Scenario& sc) {
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  const sim::RunSummary sum = loop.run();
  const double h_min = sum.safety[0].at_substeps.value;
  std::printf("mass %.2f: %s, final p = %.4f, min h = %.3g\n",
              std::any_cast<CartSettings&>(sc.model_settings).mass, sum.reason.c_str(),
              sum.final_state(0), h_min);
  return h_min;
}

int main() {
  io::register_model("cart", read_cart, build_cart);
  io::Scenario sc = io::parse_scenario(kScenario, "cart_wall.toml");
  const double h1 = run_and_report(sc);
  std::any_cast<CartSettings&>(sc.model_settings).mass = 0.5;  // a lighter cart, same file
  io::rebuild(sc);
  const double h2 = run_and_report(sc);
  return h1 >= 0.0 && h2 >= 0.0 ? 0 : 1;
}
