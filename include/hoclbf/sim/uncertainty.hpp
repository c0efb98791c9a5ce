// hoclbf::sim — what stands between the true plant and the control law: external
// disturbances acting on the plant and the sensing step that turns the true state into the
// law's state estimate (docs/simulation.md §Uncertainty). Both are optional parts of a closed
// loop; without them the law sees the true state and the plant feels no disturbance.
//
// Usage:
//   hoclbf::sim::ConstantDisturbance wind(Eigen::Vector3d(0.05, 0.0, 0.0));
//   loop.setup({.plant = &plant, .law = &law, .disturbance = &wind}, settings, x0);
#pragma once

#include <Eigen/Core>

namespace hoclbf::sim {

/// d(t, x) for the plant's disturbance channels; evaluated at every right-hand-side call of
/// the integrator (so it may vary inside a control period). Allocation-free.
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  /// d presized to the plant's layout().disturbance.
  virtual void evaluate(double t, const Eigen::VectorXd& x, Eigen::VectorXd& d) noexcept = 0;
  /// Called once before a run.
  virtual void reset() {}
};

/// The same d at every time and state (a steady wind, a constant torque).
class ConstantDisturbance final : public Disturbance {
 public:
  explicit ConstantDisturbance(Eigen::VectorXd d) : d_(std::move(d)) {}
  void evaluate(double, const Eigen::VectorXd&, Eigen::VectorXd& d) noexcept override { d = d_; }
  const Eigen::VectorXd& value() const noexcept { return d_; }

 private:
  Eigen::VectorXd d_;
};

/// The state estimate the law receives at a control step from the true state.
class Sensing {
 public:
  virtual ~Sensing() = default;
  /// x_est presized to the state dimension. Allocation-free.
  virtual void measure(double t, const Eigen::VectorXd& x_true,
                       Eigen::VectorXd& x_est) noexcept = 0;
  /// Called once before a run with the initial true state.
  virtual void reset(const Eigen::VectorXd& /*x0*/) {}
};

}  // namespace hoclbf::sim
