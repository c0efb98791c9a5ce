// hoclbf::sim::ControllerLaw — a control::Controller (the HOCLBF / base CLF-CBF program,
// docs/method.md §4–§5) as the closed loop's control law.
//
// Columns: V, δ and c of every CLF, h of every CBF (checked at sub-steps on the true state),
// p̃ of every CBF (named <cbf>_1 … <cbf>_m for m ≥ 2). A CBF switched off in the controller
// (Controller::set_cbf_active) is not a constraint yet: its h counts as a safety margin only
// where it already holds (+inf elsewhere) and its p̃ columns are NaN.
//
// Fallback chain (docs/control.md §Fallback programs): optional further controllers, stepped
// in order only when the primary step is not solved (infeasible, nonconvex, solver failure);
// the first one solved gives the input (StepReport::fallback_level = its 1-based index,
// StepReport::slack = its largest CbfSpec::slack_weight relaxation). The report keeps the
// primary's status and message, so the failure stays visible; the closed loop applies the
// fallback's input instead of its failure policy. Before a fallback step, every CBF that the
// fallback shares with the primary (by name) is switched on or off as in the primary (the
// latch state). The primary's program and its step are the same with or without fallbacks.
//
// Usage:
//   control::Controller ctrl(sys, clfs, cbfs, limits, settings, x0);
//   sim::ControllerLaw law(std::move(ctrl));
//   sim::ControllerLaw safe(std::move(primary), {std::move(relaxed), std::move(limits_only)});
//   sim::SystemPlant plant(sys, {.state = {"p", "v"}, .input = {"u"}});
//   sim::ClosedLoop loop;  loop.setup(plant, law, loop_settings, x0);  loop.run();
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "hoclbf/sim/control_law.hpp"

namespace hoclbf::control {
class Controller;
}  // namespace hoclbf::control

namespace hoclbf::sim {

class ControllerLaw : public ControlLaw, public ProgramSource {
 public:
  explicit ControllerLaw(control::Controller controller);
  /// With a fallback chain (each must have the primary's state and input dimensions; throws
  /// std::invalid_argument otherwise).
  ControllerLaw(control::Controller controller, std::vector<control::Controller> fallbacks);
  ~ControllerLaw() override;
  ControllerLaw(ControllerLaw&&) noexcept;
  ControllerLaw& operator=(ControllerLaw&&) noexcept;

  const LawLayout& layout() const noexcept override { return layout_; }
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& report) noexcept override;
  void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override;
  void reset(const Eigen::VectorXd& x0) override;
  /// The primary controller's reference source's prepare (control::ReferenceSource).
  void prepare(double t, const Eigen::VectorXd& x) noexcept override;
  int state_dim() const noexcept override;
  int input_dim() const noexcept override;
  std::string_view latest_message() const noexcept override;

  const conic::Problem& latest_program() const noexcept override;
  const conic::Settings& latest_program_settings() const noexcept override;

  control::Controller& controller() noexcept { return *controller_; }
  const control::Controller& controller() const noexcept { return *controller_; }
  int fallback_count() const noexcept { return static_cast<int>(fallbacks_.size()); }
  /// Fallback level k (1-based).
  control::Controller& fallback(int level) noexcept { return fallbacks_[level - 1]; }

 private:
  std::unique_ptr<control::Controller> controller_;
  std::vector<control::Controller> fallbacks_;
  std::vector<std::vector<int>> shared_cbf_;  // [level − 1][primary CBF] → fallback CBF or −1
  LawLayout layout_;
};

}  // namespace hoclbf::sim
