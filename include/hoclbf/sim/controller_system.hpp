// hoclbf::sim::ControllerSystem — a control::Controller (the HOCLBF / base CLF-CBF program,
// docs/method.md §4–§5) and its control::System as a ControlledSystem for the closed loop.
//
// The plant is the controller's own model ẋ = f(x) + B(x) w(u) (docs/method.md §1); the
// CLF/CBF, δ, c and p columns of the log are named after the controller's specs; the safety
// functions checked at sub-steps are the CBFs' h. Events (ground contact, …) are optional.
//
// Usage:
//   control::Controller ctrl(sys, clfs, cbfs, limits, settings, x0);
//   sim::SignalNames names{.state = {"x1", "x2"}, .state_groups = {{"x", 0, 2}},
//                          .input = {"u1", "u2"}};
//   sim::ControllerSystem plant(std::move(ctrl), names);
//   sim::ClosedLoop loop;  loop.setup(plant, settings, x0);  loop.run();
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/sim/system.hpp"

namespace hoclbf::sim {

/// The names a model gives its state and input (the rest comes from the controller).
struct SignalNames {
  std::vector<std::string> state;
  std::vector<StateGroup> state_groups;  ///< empty → one group per state entry
  std::vector<std::string> input;
};

/// Optional events: names, g(t, x, out) (allocation-free) and their meaning.
struct EventSpec {
  std::vector<std::string> names;
  std::function<void(double, const Eigen::VectorXd&, Eigen::VectorXd&)> evaluate;
  std::function<EventVerdict(int, double, const Eigen::VectorXd&)> classify;
  /// Optional state projection after each control period (e.g. quaternion renormalisation).
  std::function<void(Eigen::VectorXd&)> project;
};

class ControllerSystem final : public ControlledSystem {
 public:
  /// Validates the names against the controller's dimensions (std::invalid_argument).
  ControllerSystem(control::Controller controller, SignalNames names, EventSpec events = {});

  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override;
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& report) noexcept override;
  void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override;
  void events(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept override;
  void project_state(Eigen::VectorXd& x) noexcept override;
  void reset() override;
  EventVerdict classify_event(int index, double t, const Eigen::VectorXd& x) const override;

  const conic::Problem* latest_program() const noexcept override { return &controller_.problem(); }
  const conic::Settings* latest_program_settings() const noexcept override {
    return &controller_.settings().solver;
  }

  std::string_view latest_message() const noexcept override { return controller_.result().message; }

  control::Controller& controller() noexcept { return controller_; }
  const control::Controller& controller() const noexcept { return controller_; }

 private:
  control::Controller controller_;
  SignalLayout layout_;
  EventSpec events_;
  Eigen::VectorXd f_, w_;
  Eigen::MatrixXd B_;
};

/// The sim status of a controller status (Solved → Ok, ReducedAccuracy → ReducedAccuracy…).
StepStatus from_control(control::StepStatus s) noexcept;

}  // namespace hoclbf::sim
