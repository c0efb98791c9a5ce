// Hand-written plants and control laws for the closed-loop tests: each pair has an analytic
// solution, so the simulator is checked against closed forms, not against itself.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "hoclbf/sim/control_law.hpp"
#include "hoclbf/sim/events.hpp"
#include "hoclbf/sim/plant.hpp"
#include "hoclbf/sim/uncertainty.hpp"

namespace hoclbf::sim::testing {

// Signal names without designated initializers (GCC's -Wmissing-field-initializers).
inline PlantLayout plant_layout(std::vector<std::string> state, std::vector<StateGroup> groups,
                                std::vector<std::string> input,
                                std::vector<std::string> disturbance = {}) {
  PlantLayout L;
  L.state = std::move(state);
  L.state_groups = std::move(groups);
  L.input = std::move(input);
  L.disturbance = std::move(disturbance);
  return L;
}
inline LawLayout law_layout(std::vector<std::string> clf, std::vector<std::string> cbf = {}) {
  LawLayout L;
  L.clf = std::move(clf);
  L.cbf = std::move(cbf);
  return L;
}

// A plant with fixed signal names; subclasses write the dynamics.
class NamedPlant : public Plant {
 public:
  NamedPlant(PlantLayout layout, int state_dim, int input_dim) : layout_(std::move(layout)) {
    validate(layout_, state_dim, input_dim);
  }
  const PlantLayout& layout() const noexcept override { return layout_; }

 private:
  PlantLayout layout_;
};

// A control law with fixed columns and declared dimensions (−1: any).
class NamedLaw : public ControlLaw {
 public:
  explicit NamedLaw(LawLayout layout = {}, int state_dim = -1, int input_dim = -1)
      : layout_(std::move(layout)), n_(state_dim), m_(input_dim) {}
  const LawLayout& layout() const noexcept override { return layout_; }
  int state_dim() const noexcept override { return n_; }
  int input_dim() const noexcept override { return m_; }

 private:
  LawLayout layout_;
  int n_, m_;
};

// u = 0 whatever the state.
class ZeroLaw final : public NamedLaw {
 public:
  using NamedLaw::NamedLaw;
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u.setZero();
  }
};

// ẋ = u (one state, one input).
class IntegratorPlant final : public NamedPlant {
 public:
  IntegratorPlant() : NamedPlant(plant_layout({"x"}, {{"x", 0, 1}}, {"u"}), 1, 1) {}
  void dynamics(double, const Eigen::VectorXd&, const Eigen::VectorXd& u, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = u(0);
  }
};

// docs/method.md §7 applied element-wise in R²: ẋ = 10x² − 5x√u with the closed-form
// min-norm CLF control u = (2x + 2)², which gives ẋ = −10x, x(t) = x₀e^{−10t}.
class Example1Plant final : public NamedPlant {
 public:
  Example1Plant() : NamedPlant(plant_layout({"x1", "x2"}, {{"x", 0, 2}}, {"u1", "u2"}), 2, 2) {}
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    for (Eigen::Index i = 0; i < 2; ++i)
      xdot(i) = 10.0 * x(i) * x(i) - 5.0 * x(i) * std::sqrt(std::max(u(i), 0.0));
  }
};

class Example1Law final : public NamedLaw {
 public:
  Example1Law() : NamedLaw(law_layout({"V"}), 2, 2) {}
  void control(double, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& r) noexcept override {
    for (Eigen::Index i = 0; i < 2; ++i) u(i) = (2.0 * x(i) + 2.0) * (2.0 * x(i) + 2.0);
    r.clf(0) = x.squaredNorm();
  }
};

struct Example1ClosedForm {
  Example1Plant plant;
  Example1Law law;
};

// A law for ẋ = u that fails on chosen steps (to exercise the failure policy): the Ok input
// on step k is u = k + 1, so the applied input reveals which rule supplied it.
class FailingLaw final : public NamedLaw {
 public:
  FailingLaw(int fail_from, int fail_to, bool nan_instead)
      : NamedLaw({}, 1, 1), fail_from_(fail_from), fail_to_(fail_to), nan_(nan_instead) {}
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
  void reset(const Eigen::VectorXd&) override { calls_ = 0; }

 private:
  int fail_from_, fail_to_;
  bool nan_;
  int calls_ = 0;
};

struct FailingIntegrator {
  explicit FailingIntegrator(int fail_from, int fail_to, bool nan_instead = false)
      : law(fail_from, fail_to, nan_instead) {}
  IntegratorPlant plant;
  FailingLaw law;
};

// A law for ẋ = u whose primary step fails on steps fail_from … fail_to, where its fallback
// level 2 supplies u = −(k + 1) with the slack 0.1·k (other steps: Ok, u = k + 1). The failure
// message names the step and is overwritten on every call, so a copy must be taken at once.
class FallbackLaw final : public NamedLaw {
 public:
  FallbackLaw(int fail_from, int fail_to)
      : NamedLaw({}, 1, 1), fail_from_(fail_from), fail_to_(fail_to) {}
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u,
               StepReport& r) noexcept override {
    const int k = calls_++;
    message_[0] = static_cast<char>('0' + k % 10);
    if (k >= fail_from_ && k <= fail_to_) {
      r.status = StepStatus::Infeasible;
      r.message = std::string_view(message_, sizeof message_ - 1);
      r.fallback_level = 2;
      r.slack = 0.1 * k;
      u(0) = -(k + 1.0);
      return;
    }
    u(0) = k + 1.0;
  }
  std::string_view latest_message() const noexcept override {
    return std::string_view(message_, sizeof message_ - 1);
  }
  void reset(const Eigen::VectorXd&) override { calls_ = 0; }

 private:
  int fail_from_, fail_to_;
  int calls_ = 0;
  char message_[18] = "? wall vs u_limit";
};

// ẋ = −1 from x = 1 with the ground event g = x, classified as a landing, and the safety
// function h = x − x_unsafe: negative before touchdown when x_unsafe > 0.
class DescentLaw final : public NamedLaw {
 public:
  explicit DescentLaw(double x_unsafe) : NamedLaw(law_layout({}, {"floor"}), 1, 1), x_(x_unsafe) {}
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u(0) = -1.0;
  }
  void safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override {
    h(0) = x(0) - x_;
  }

 private:
  double x_;
};

struct Descent {
  explicit Descent(double x_unsafe) : law(x_unsafe) {}
  IntegratorPlant plant;
  DescentLaw law;
  FunctionEvents events{{"ground"},
                        [](double, const Eigen::VectorXd& x, Eigen::VectorXd& g) { g(0) = x(0); },
                        [](int, double, const Eigen::VectorXd&) {
                          return EventVerdict{Outcome::Landed, "touchdown"};
                        }};
};

// ẋ = 1 with the safety function h(x) = (x − 0.015)² − 1e-6: positive at every control
// step of dt = 0.01 (x = 0, 0.01, 0.02, …) and negative only for x ∈ (0.014, 0.016), i.e.
// between two control steps; its minimum −1e-6 is at t = 0.015.
class DipLaw final : public NamedLaw {
 public:
  DipLaw() : NamedLaw(law_layout({}, {"dip"}), 1, 1) {}
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    u(0) = 1.0;
  }
  void safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override {
    h(0) = (x(0) - 0.015) * (x(0) - 0.015) - 1e-6;
  }
};

struct DipBetweenSteps {
  IntegratorPlant plant;
  DipLaw law;
};

// Free fall ż = v, v̇ = −1 + a from z = 1, v = 0 with a = 0 and the event g = z (ground
// contact): contact at t = √2.
class FreeFallPlant final : public NamedPlant {
 public:
  FreeFallPlant() : NamedPlant(plant_layout({"z", "v"}, {{"z", 0, 1}, {"v", 1, 1}}, {"a"}), 2, 1) {}
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = x(1);
    xdot(1) = -1.0 + u(0);
  }
};

struct FreeFall {
  FreeFallPlant plant;
  ZeroLaw law{{}, 2, 1};
  FunctionEvents events{{"ground_contact"},
                        [](double, const Eigen::VectorXd& x, Eigen::VectorXd& g) { g(0) = x(0); }};
};

// ẋ = x² from x = 1 blows up at t = 1: the integrator cannot pass it.
class BlowUpPlant final : public NamedPlant {
 public:
  BlowUpPlant() : NamedPlant(plant_layout({"x"}, {{"x", 0, 1}}, {"u"}), 1, 1) {}
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd&, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = x(0) * x(0);
  }
};

struct BlowUp {
  BlowUpPlant plant;
  ZeroLaw law{{}, 1, 1};
};

// ẋ = 0 whose state projection turns the state into NaN after the second period: the
// loop must end the run (non-finite state) instead of calling the law on NaN.
class NanAfterProjectionPlant final : public NamedPlant {
 public:
  NanAfterProjectionPlant() : NamedPlant(plant_layout({"x"}, {{"x", 0, 1}}, {"u"}), 1, 1) {}
  void dynamics(double, const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::VectorXd&,
                Eigen::VectorXd& xdot) noexcept override {
    xdot(0) = 0.0;
  }
  void project_state(Eigen::VectorXd& x) noexcept override {
    if (++projections == 2) x(0) = std::numeric_limits<double>::quiet_NaN();
  }
  int projections = 0;
};

class CountingZeroLaw final : public NamedLaw {
 public:
  CountingZeroLaw() : NamedLaw({}, 1, 1) {}
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u, StepReport&) noexcept override {
    ++controls;
    u(0) = 0.0;
  }
  int controls = 0;
};

struct NanAfterProjection {
  NanAfterProjectionPlant plant;
  CountingZeroLaw law;
};

// Adds a fixed bias to the true state: the law's estimate is x + b.
class BiasSensing final : public Sensing {
 public:
  explicit BiasSensing(Eigen::VectorXd bias) : bias_(std::move(bias)) {}
  void measure(double, const Eigen::VectorXd& x_true, Eigen::VectorXd& x_est) noexcept override {
    x_est = x_true + bias_;
  }
  const Eigen::VectorXd& bias() const noexcept { return bias_; }

 private:
  Eigen::VectorXd bias_;
};

}  // namespace hoclbf::sim::testing
