// hoclbf::control::PidPlanner — intermediate desired state of one CLF group
// (docs/method.md §5, the recommended reading):
//
//   e = s_f − s,   s_d = s + K_P e + K_I ∫e dt + K_D ė
//
// K_P = 1, K_I = K_D = 0 gives s_d = s_f. A quaternion group flips s_f to the hemisphere of
// the current q before forming e (shortest rotation), renormalises s_d, and picks the sign
// with s_dᵀq ≥ 0. ∫e is a left-rectangle sum and ė a backward difference over the times
// passed to desired(); the first call after reset() uses ∫e = 0 and ė = 0.
//
// Usage:
//   PidPlanner planner(3, {.kp = 0.5, .ki = 0.0, .kd = 0.1});
//   Eigen::VectorXd s_d(3);
//   planner.desired(t, s, s_f, s_d);   // allocation-free, noexcept
//   planner.reset();                   // forget the integral and the previous error
#pragma once

#include <Eigen/Core>

namespace hoclbf::control {

/// Gains of one group (scalars applied to every component). Defaults: s_d = s_f.
struct PidGains {
  double kp = 1.0;
  double ki = 0.0;
  double kd = 0.0;
};

class PidPlanner {
 public:
  PidPlanner() = default;
  PidPlanner(int dim, PidGains gains, bool quaternion = false);

  /// s_d for the group value s and final target s_f at time t (all of size dim).
  void desired(double t, const Eigen::VectorXd& s, const Eigen::VectorXd& s_f,
               Eigen::VectorXd& s_d) noexcept;
  void reset() noexcept;

  int dim() const { return static_cast<int>(integral_.size()); }
  const PidGains& gains() const { return gains_; }
  bool quaternion() const { return quaternion_; }
  const Eigen::VectorXd& integral() const { return integral_; }

 private:
  PidGains gains_;
  bool quaternion_ = false;
  bool started_ = false;
  double t_prev_ = 0.0;
  Eigen::VectorXd integral_, e_prev_, e_, target_;
};

}  // namespace hoclbf::control
