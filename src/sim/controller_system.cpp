#include "hoclbf/sim/controller_system.hpp"

#include <stdexcept>

namespace hoclbf::sim {

StepStatus from_control(control::StepStatus s) noexcept {
  switch (s) {
    case control::StepStatus::Solved:
      return StepStatus::Ok;
    case control::StepStatus::ReducedAccuracy:
      return StepStatus::ReducedAccuracy;
    case control::StepStatus::Infeasible:
      return StepStatus::Infeasible;
    case control::StepStatus::Nonconvex:
      return StepStatus::Nonconvex;
    case control::StepStatus::SolverFailed:
      return StepStatus::SolverFailed;
    case control::StepStatus::InvalidState:
      return StepStatus::InvalidState;
  }
  return StepStatus::SolverFailed;
}

ControllerSystem::ControllerSystem(control::Controller controller, SignalNames names,
                                   EventSpec events)
    : controller_(std::move(controller)), events_(std::move(events)) {
  const control::System& sys = controller_.system();
  const int n = sys.state_dim();
  const int m = sys.input_dim();
  if (static_cast<int>(names.state.size()) != n)
    throw std::invalid_argument("ControllerSystem: " + std::to_string(names.state.size()) +
                                " state names for a state of dimension " + std::to_string(n));
  if (static_cast<int>(names.input.size()) != m)
    throw std::invalid_argument("ControllerSystem: " + std::to_string(names.input.size()) +
                                " input names for an input of dimension " + std::to_string(m));
  if (names.state_groups.empty())
    for (int i = 0; i < n; ++i)
      names.state_groups.push_back({names.state[static_cast<std::size_t>(i)], i, 1});
  int next = 0;
  for (const auto& g : names.state_groups) {
    if (g.offset != next || g.size < 1)
      throw std::invalid_argument("ControllerSystem: state group \"" + g.name +
                                  "\" must start at " + std::to_string(next) +
                                  " with size >= 1 (groups cover the state in order)");
    next += g.size;
  }
  if (next != n)
    throw std::invalid_argument("ControllerSystem: state groups cover " + std::to_string(next) +
                                " of " + std::to_string(n) + " state entries");
  if (!events_.names.empty() && !events_.evaluate)
    throw std::invalid_argument("ControllerSystem: events named but no event function");

  layout_.state = std::move(names.state);
  layout_.state_groups = std::move(names.state_groups);
  layout_.input = std::move(names.input);
  for (const auto& c : controller_.clfs()) {
    layout_.clf.push_back(c.name);
    layout_.delta.push_back(c.name);
    layout_.rate.push_back(c.name);
  }
  for (const auto& c : controller_.cbfs()) {
    layout_.cbf.push_back(c.name);
    // p̃ has one coefficient per order (method.md §3): name them <cbf>_1 … <cbf>_m.
    if (c.relative_degree == 1) {
      layout_.class_k.push_back(c.name);
    } else {
      for (int k = 1; k <= c.relative_degree; ++k)
        layout_.class_k.push_back(c.name + "_" + std::to_string(k));
    }
  }
  layout_.events = events_.names;
  f_ = Eigen::VectorXd::Zero(n);
  w_ = Eigen::VectorXd::Zero(sys.augmented_input_dim());
  B_ = Eigen::MatrixXd::Zero(n, sys.augmented_input_dim());
}

void ControllerSystem::dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                Eigen::VectorXd& xdot) noexcept {
  // ẋ = f(x) + B(x) w(u) (docs/method.md §1), with preallocated f, B, w.
  const control::System& sys = controller_.system();
  sys.drift<double>(x, f_);
  sys.input_matrix(x, B_);
  sys.augmented_input(u, w_);
  xdot = f_;
  xdot.noalias() += B_ * w_;
}

void ControllerSystem::control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                               StepReport& report) noexcept {
  const control::StepResult& r = controller_.step(t, x);
  report.status = from_control(r.status);
  report.message = r.message;
  report.solver_iterations = r.iterations;
  u = r.u;
  report.clf = r.clf_value;
  report.delta = r.delta;
  report.rate = r.c;
  report.class_k = r.p;
}

void ControllerSystem::safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept {
  const auto& cbfs = controller_.cbfs();
  for (std::size_t k = 0; k < cbfs.size(); ++k) h(static_cast<Eigen::Index>(k)) = cbfs[k].h(x);
}

void ControllerSystem::events(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept {
  if (events_.evaluate) events_.evaluate(t, x, g);
}

void ControllerSystem::project_state(Eigen::VectorXd& x) noexcept {
  if (events_.project) events_.project(x);
}

void ControllerSystem::reset() {
  controller_.reset();
}

EventVerdict ControllerSystem::classify_event(int index, double t, const Eigen::VectorXd& x) const {
  if (events_.classify) return events_.classify(index, t, x);
  return ControlledSystem::classify_event(index, t, x);
}

}  // namespace hoclbf::sim
