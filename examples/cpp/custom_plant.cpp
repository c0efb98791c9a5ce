// A plant of your own, apart from the controller's model: the controller believes a cart of
// mass 1 (p̈ = u), the true cart has mass 1.25 and a steady push d = 0.05 toward a wall at
// p = 1 (p̈ = u/1.25 + d). The HOCBF only knows its model, so under the mismatch its own
// barrier h = 0.9 − p is violated (at rest it settles where u/1.25 + d = 0, h = −d·1.25); the
// 0.1 margin between the barrier and the wall absorbs that, and an event rule ends the run as
// failed if the TRUE cart ever touches the wall. Exits 1 unless the nominal run keeps h ≥ 0,
// the mismatched run never touches the wall, and the mismatch really changed the run.
#include <cmath>
#include <cstdio>
#include <hoclbf/control/controller.hpp>
#include <hoclbf/sim/closed_loop.hpp>
#include <hoclbf/sim/controller_law.hpp>
#include <string>

using namespace hoclbf;

// The true dynamics: x = (p, v), input u, one disturbance channel (a force per unit mass).
class Cart final : public sim::Plant {
 public:
  explicit Cart(double mass) : mass_(mass) {
    layout_.state = {"p", "v"};
    layout_.input = {"u"};
    layout_.disturbance = {"push"};
  }
  const sim::PlantLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = x(1);
    xdot(1) = u(0) / mass_ + (d.size() != 0 ? d(0) : 0.0);  // d is empty without a source
  }

 private:
  sim::PlantLayout layout_;
  double mass_;
};

control::Controller believed_controller(const Eigen::VectorXd& x0) {
  control::System model(  // the controller's model: mass 1, no push
      2, 1, {}, [](const auto& x, auto& f) { f << x(1), 0.0 * x(1); },
      [](const auto&, auto& B) { B << 0.0, 1.0; });
  control::ClfSpec clf;
  clf.name = "position";
  clf.relative_degree = 2;
  clf.group_dim = 1;
  clf.group = control::VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, 2.0);
  control::CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = control::ScalarField([](const auto& x) { return 0.9 - x(0); });  // 0.1 margin
  wall.base.p_fixed_k = {2.0, 1.0};
  control::ControllerSettings s;
  s.mode = control::Mode::Base;
  return control::Controller(model, {clf}, {wall}, control::InputLimits{}.box(0, -1.0, 1.0), s, x0);
}

sim::RunSummary fly(sim::Plant& plant, sim::Disturbance* disturbance, const Eigen::VectorXd& x0) {
  sim::ControllerLaw law(believed_controller(x0));
  // The true wall: g = 1 − p crossing zero ends the run as failed.
  sim::FunctionEvents wall_contact(
      {"wall_contact"},
      [](double, const Eigen::VectorXd& x, Eigen::VectorXd& g) { g(0) = 1.0 - x(0); },
      [](int, double, const Eigen::VectorXd&) {
        return sim::EventVerdict{sim::Outcome::Failed, "the cart hit the wall"};
      });
  sim::LoopSettings settings;
  settings.dt = 0.01;
  settings.t_max = 10.0;
  sim::ClosedLoop loop;
  loop.setup({.plant = &plant, .law = &law, .events = &wall_contact, .disturbance = disturbance},
             settings, x0);
  return loop.run();
}

int main() {
  Eigen::VectorXd x0(2);
  x0 << 0.0, 0.5;
  Cart nominal(1.0), heavy(1.25);
  sim::ConstantDisturbance push(Eigen::VectorXd::Constant(1, 0.05));
  const sim::RunSummary a = fly(nominal, nullptr, x0);
  const sim::RunSummary b = fly(heavy, &push, x0);
  // h is checked on the true state at every control step and integrator sub-step.
  const double h_a = a.safety[0].at_substeps.value, h_b = b.safety[0].at_substeps.value;
  std::printf("nominal:        %s, final p = %.6f, min h = %.3g\n",
              std::string(sim::to_string(a.outcome)).c_str(), a.final_state(0), h_a);
  std::printf("heavier+pushed: %s, final p = %.6f, min h = %.3g (the wall is at h = -0.1)\n",
              std::string(sim::to_string(b.outcome)).c_str(), b.final_state(0), h_b);
  const bool differs = std::abs(a.final_state(0) - b.final_state(0)) > 1e-4;
  const bool wall_untouched = b.outcome != sim::Outcome::Failed;
  return h_a >= 0.0 && wall_untouched && differs ? 0 : 1;
}
