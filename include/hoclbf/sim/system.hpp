// hoclbf::sim — what the closed loop needs from a controlled system (docs/simulation.md)
//
// A ControlledSystem bundles the plant ẋ = F(t, x, u), the per-step controller (planner +
// convex program, or any control law), the safety functions h_k(x) of its CBFs and optional
// scalar event functions (e.g. altitude for ground contact). The simulator (closed_loop.hpp)
// only talks to this interface, so a hand-written control law, the HOCLBF controller of the
// control layer and a model from the models layer plug in the same way.
//
// Usage:
//   class MySystem final : public hoclbf::sim::ControlledSystem {
//     const SignalLayout& layout() const noexcept override { return layout_; }
//     void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
//                   Eigen::VectorXd& xdot) noexcept override { xdot = -x + u; }
//     void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
//                  StepReport& r) noexcept override { u = -x; r.status = StepStatus::Ok; }
//     void safety(double, const Eigen::VectorXd&, Eigen::VectorXd&) noexcept override {}
//   };
//
// Every method called while stepping (dynamics, control, safety, events, project_state) must
// not allocate and must not throw: it writes into vectors the simulator sized at setup from
// layout().
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>
#include "hoclbf/conic/solver.hpp"

namespace hoclbf::sim {

/// Result of one control step, as the simulator classifies it.
enum class StepStatus : std::uint8_t {
  Ok,               ///< the program was solved (or the control law produced an input)
  ReducedAccuracy,  ///< solved to the solver's reduced tolerances; the input is used
  Infeasible,       ///< the per-step program has no solution (certificate found)
  Nonconvex,        ///< a row breaks Theorem 1 at this state (docs/method.md §1)
  SolverFailed,     ///< the solver stopped without an answer (iterations, numerics)
  InvalidState,     ///< the controller rejected the state (non-finite derivatives)
  InvalidInput,     ///< the controller returned a non-finite input (set by the simulator)
};
inline constexpr int kStepStatusCount = 7;
/// "ok", "reduced_accuracy", "infeasible", "nonconvex", "solver_failed", "invalid_state",
/// "invalid_input".
std::string_view to_string(StepStatus status) noexcept;
/// Ok or ReducedAccuracy: the controller's input is applied; otherwise the failure policy.
constexpr bool is_ok(StepStatus s) noexcept {
  return s == StepStatus::Ok || s == StepStatus::ReducedAccuracy;
}

/// A named block of consecutive state entries (e.g. "r" = 3 entries of the rocket state).
struct StateGroup {
  std::string name;
  int offset = 0;
  int size = 1;
};

/// Names of every signal; their counts size the simulator's buffers and the log columns.
struct SignalLayout {
  std::vector<std::string> state;        ///< one name per state entry
  std::vector<StateGroup> state_groups;  ///< covers the state, in order, without overlap
  std::vector<std::string> input;        ///< one name per input entry
  std::vector<std::string> clf;          ///< CLF/HOCLF values V_i reported per step
  std::vector<std::string> cbf;          ///< safety functions h_k (also checked at sub-steps)
  std::vector<std::string> delta;        ///< CLF relaxations δ_i
  std::vector<std::string> rate;         ///< CLF rates c_i
  std::vector<std::string> class_k;      ///< class-K coefficients p_k
  std::vector<std::string> events;       ///< event functions; a run stops when one crosses to ≤ 0

  /// The group named `name`, or nullptr.
  const StateGroup* group(std::string_view name) const noexcept;
};

/// Filled by ControlledSystem::control(); vectors are sized by the simulator from the layout.
struct StepReport {
  StepStatus status = StepStatus::Ok;
  std::string_view message;  ///< static text explaining a non-Ok status
  Eigen::VectorXd clf, delta, rate, class_k;
  int solver_iterations = 0;

  void resize(const SignalLayout& layout);
};

/// How a run ended.
enum class Outcome : std::uint8_t { Converged, Landed, Stopped, TimeLimit, Failed };
/// "converged", "landed", "stopped", "time_limit", "failed".
std::string_view to_string(Outcome outcome) noexcept;

/// The meaning a system gives to one of its events firing (called after the run).
struct EventVerdict {
  Outcome outcome = Outcome::Stopped;
  std::string reason;
};

class ControlledSystem {
 public:
  virtual ~ControlledSystem() = default;

  virtual const SignalLayout& layout() const noexcept = 0;

  /// ẋ = F(t, x, u) with u held constant over the control period (zero-order hold).
  virtual void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                        Eigen::VectorXd& xdot) noexcept = 0;

  /// One control step at (t, x): writes u (size = layout().input) and the report.
  virtual void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                       StepReport& report) noexcept = 0;

  /// h_k(x) for every safety function (size = layout().cbf); h ≥ 0 is safe.
  virtual void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept = 0;

  /// Event functions g_j(x) (size = layout().events); the default has none.
  virtual void events(double /*t*/, const Eigen::VectorXd& /*x*/, Eigen::VectorXd& /*g*/) noexcept {
  }

  /// Called after each control period's propagation, e.g. to renormalise a quaternion.
  virtual void project_state(Eigen::VectorXd& /*x*/) noexcept {}

  /// Called once before a run (resets planner integrators and warm starts).
  virtual void reset() {}

  /// What event `index` firing at (t, x) means; the default: the run "stopped".
  virtual EventVerdict classify_event(int index, double t, const Eigen::VectorXd& x) const;

  /// The conic program of the latest control step and its solver settings, for dumping a
  /// failed step as a `hoclbf solve` file; nullptr for a control law without a program.
  virtual const conic::Problem* latest_program() const noexcept { return nullptr; }
  virtual const conic::Settings* latest_program_settings() const noexcept { return nullptr; }
  /// The latest control step's explanation of a failure (e.g. "infeasible: glide_slope
  /// HOCBF vs thrust_max"); valid until the next step.
  virtual std::string_view latest_message() const noexcept { return {}; }
};

}  // namespace hoclbf::sim
