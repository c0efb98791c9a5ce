// PID planner of docs/method.md §5 (recommended reading s_d = s + K_P e + K_I ∫e + K_D ė).
#include "hoclbf/control/planner.hpp"

namespace hoclbf::control {

PidPlanner::PidPlanner(int dim, PidGains gains, bool quaternion)
    : gains_(gains),
      quaternion_(quaternion),
      integral_(Eigen::VectorXd::Zero(dim)),
      e_prev_(Eigen::VectorXd::Zero(dim)),
      e_(Eigen::VectorXd::Zero(dim)),
      target_(Eigen::VectorXd::Zero(dim)) {}

void PidPlanner::reset() noexcept {
  started_ = false;
  t_prev_ = 0.0;
  integral_.setZero();
  e_prev_.setZero();
}

void PidPlanner::desired(double t, const Eigen::VectorXd& s, const Eigen::VectorXd& s_f,
                         Eigen::VectorXd& s_d) noexcept {
  target_ = s_f;
  // q and −q are the same attitude: aim at the copy of the target nearest the current q.
  if (quaternion_ && target_.dot(s) < 0.0) target_ = -target_;
  e_ = target_ - s;
  const double dt = started_ ? t - t_prev_ : 0.0;
  if (dt > 0.0) integral_ += dt * e_;
  s_d = s + gains_.kp * e_ + gains_.ki * integral_;
  if (dt > 0.0 && gains_.kd != 0.0) s_d += (gains_.kd / dt) * (e_ - e_prev_);
  if (quaternion_) {
    const double norm = s_d.norm();
    if (norm > 0.0) s_d /= norm;
    if (s_d.dot(s) < 0.0) s_d = -s_d;
  }
  e_prev_ = e_;
  t_prev_ = t;
  started_ = true;
}

}  // namespace hoclbf::control
