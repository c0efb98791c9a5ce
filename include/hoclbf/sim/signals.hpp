// hoclbf::sim — the signals a closed loop records (docs/simulation.md): names of every state,
// input, CLF/CBF column and event, the per-step report of a control law, and the outcome of a
// run. Shared by the plant, the control law, the event rules and the closed loop.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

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

/// Names of every signal of a closed loop: the plant's (state, input, disturbance channels),
/// the control law's (CLF/CBF columns) and the event rule's. Their counts size the
/// simulator's buffers and the log columns.
struct SignalLayout {
  std::vector<std::string> state;        ///< one name per state entry
  std::vector<StateGroup> state_groups;  ///< covers the state, in order, without overlap
  std::vector<std::string> input;        ///< one name per input entry
  std::vector<std::string> disturbance;  ///< the plant's external disturbance channels
  std::vector<std::string> clf;          ///< CLF/HOCLF values V_i reported per step
  std::vector<std::string> cbf;          ///< safety functions h_k (also checked at sub-steps)
  std::vector<std::string> delta;        ///< CLF relaxations δ_i
  std::vector<std::string> rate;         ///< CLF rates c_i
  std::vector<std::string> class_k;      ///< class-K coefficients p_k
  std::vector<std::string> events;       ///< event functions; a run stops when one crosses to ≤ 0

  /// The group named `name`, or nullptr.
  const StateGroup* group(std::string_view name) const noexcept;
};

/// Filled by ControlLaw::control(); vectors are sized by the simulator from the layout.
struct StepReport {
  StepStatus status = StepStatus::Ok;
  std::string_view message;  ///< text explaining a non-Ok status, valid until the next step
  Eigen::VectorXd clf, delta, rate, class_k;
  int solver_iterations = 0;
  /// 0: the law's primary program produced the input (or failed, see status). k ≥ 1: the
  /// primary step failed with `status` and the law's fallback level k produced the (finite)
  /// input, which the loop applies instead of its failure policy (docs/simulation.md).
  int fallback_level = 0;
  /// The largest relaxation of a safety row in the program that produced the input (0: none).
  double slack = 0.0;

  void resize(const SignalLayout& layout);
};

/// How a run ended. A run that would be Converged or Landed but in which some safety function
/// was < 0 (or NaN) at a control step or integrator sub-step is ConvergedUnsafe /
/// LandedUnsafe instead: a failure, never a success.
enum class Outcome : std::uint8_t {
  Converged,
  Landed,
  Stopped,
  TimeLimit,
  Failed,
  ConvergedUnsafe,
  LandedUnsafe
};
/// "converged", "landed", "stopped", "time_limit", "failed", "converged_unsafe",
/// "landed_unsafe".
std::string_view to_string(Outcome outcome) noexcept;
/// Converged, Landed or Stopped: the run reached its goal (or an event of no verdict) safely.
constexpr bool is_success(Outcome o) noexcept {
  return o == Outcome::Converged || o == Outcome::Landed || o == Outcome::Stopped;
}

/// The meaning an event rule gives to one of its events firing (called after the run).
struct EventVerdict {
  Outcome outcome = Outcome::Stopped;
  std::string reason;
};

}  // namespace hoclbf::sim
