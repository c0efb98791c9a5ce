// Hand-written systems for the closed-loop tests: each has an analytic solution, so the
// simulator is checked against closed forms, not against itself.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "hoclbf/sim/system.hpp"

namespace hoclbf::sim::testing {

// docs/method.md §7 applied element-wise in R²: ẋ = 10x² − 5x√u with the closed-form
// min-norm CLF control u = (2x + 2)², which gives ẋ = −10x, x(t) = x₀e^{−10t}.
class Example1ClosedForm final : public ControlledSystem {
 public:
  Example1ClosedForm() {
    layout_.state = {"x1", "x2"};
    layout_.state_groups = {{"x", 0, 2}};
    layout_.input = {"u1", "u2"};
    layout_.clf = {"V"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override {
    for (Eigen::Index i = 0; i < 2; ++i)
      xdot(i) = 10.0 * x(i) * x(i) - 5.0 * x(i) * std::sqrt(std::max(u(i), 0.0));
  }
  void control(double, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& r) noexcept override {
    for (Eigen::Index i = 0; i < 2; ++i) u(i) = (2.0 * x(i) + 2.0) * (2.0 * x(i) + 2.0);
    r.clf(0) = x.squaredNorm();
  }
  void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}

 private:
  SignalLayout layout_;
};

// ẋ = u, with a controller that fails on chosen steps (to exercise the failure policy):
// the Ok input on step k is u = k + 1, so the applied input reveals which rule supplied it.
class FailingIntegrator final : public ControlledSystem {
 public:
  explicit FailingIntegrator(int fail_from, int fail_to, bool nan_instead = false)
      : fail_from_(fail_from), fail_to_(fail_to), nan_(nan_instead) {
    layout_.state = {"x"};
    layout_.state_groups = {{"x", 0, 1}};
    layout_.input = {"u"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd&, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = u(0);
  }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u,
               StepReport& r) noexcept override {
    const int k = calls_++;
    if (k >= fail_from_ && k <= fail_to_) {
      if (nan_) {
        u(0) = std::numeric_limits<double>::quiet_NaN();  // claims Ok, returns NaN
      } else {
        r.status = StepStatus::Infeasible;
        r.message = "test infeasibility";
        u(0) = std::numeric_limits<double>::quiet_NaN();  // garbage the loop must not use
      }
      return;
    }
    u(0) = k + 1.0;
  }
  void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}
  void reset() override { calls_ = 0; }

 private:
  SignalLayout layout_;
  int fail_from_, fail_to_;
  bool nan_;
  int calls_ = 0;
};

// ẋ = 1 with the safety function h(x) = (x − 0.015)² − 1e-6: positive at every control
// step of dt = 0.01 (x = 0, 0.01, 0.02, …) and negative only for x ∈ (0.014, 0.016), i.e.
// between two control steps; its minimum −1e-6 is at t = 0.015.
class DipBetweenSteps final : public ControlledSystem {
 public:
  DipBetweenSteps() {
    layout_.state = {"x"};
    layout_.state_groups = {{"x", 0, 1}};
    layout_.input = {"u"};
    layout_.cbf = {"dip"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd&, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = u(0);
  }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u(0) = 1.0;
  }
  void safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override {
    h(0) = (x(0) - 0.015) * (x(0) - 0.015) - 1e-6;
  }

 private:
  SignalLayout layout_;
};

// Free fall ż = v, v̇ = −1 from z = 1, v = 0 with the event g = z (ground contact):
// contact at t = √2.
class FreeFall final : public ControlledSystem {
 public:
  FreeFall() {
    layout_.state = {"z", "v"};
    layout_.state_groups = {{"z", 0, 1}, {"v", 1, 1}};
    layout_.input = {"a"};
    layout_.events = {"ground_contact"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = x(1);
    xdot(1) = -1.0 + u(0);
  }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u(0) = 0.0;
  }
  void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}
  void events(double, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept override {
    g(0) = x(0);
  }

 private:
  SignalLayout layout_;
};

// ẋ = x² from x = 1 blows up at t = 1: the integrator cannot pass it.
class BlowUp final : public ControlledSystem {
 public:
  BlowUp() {
    layout_.state = {"x"};
    layout_.state_groups = {{"x", 0, 1}};
    layout_.input = {"u"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = x(0) * x(0);
  }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u(0) = 0.0;
  }
  void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}

 private:
  SignalLayout layout_;
};

// ẋ = 0 whose state projection turns the state into NaN after the second period: the
// loop must end the run (non-finite state) instead of calling the controller on NaN.
class NanAfterProjection final : public ControlledSystem {
 public:
  NanAfterProjection() {
    layout_.state = {"x"};
    layout_.state_groups = {{"x", 0, 1}};
    layout_.input = {"u"};
  }
  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd&, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = 0.0;
  }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    ++controls;
    u(0) = 0.0;
  }
  void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}
  void project_state(Eigen::VectorXd& x) noexcept override {
    if (++projections == 2) x(0) = std::numeric_limits<double>::quiet_NaN();
  }
  int controls = 0, projections = 0;

 private:
  SignalLayout layout_;
};

}  // namespace hoclbf::sim::testing
