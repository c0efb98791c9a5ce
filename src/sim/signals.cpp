// Names of the closed loop's signals and outcomes (docs/simulation.md).
#include "hoclbf/sim/signals.hpp"

#include <limits>

namespace hoclbf::sim {

std::string_view to_string(StepStatus status) noexcept {
  switch (status) {
    case StepStatus::Ok:
      return "ok";
    case StepStatus::ReducedAccuracy:
      return "reduced_accuracy";
    case StepStatus::Infeasible:
      return "infeasible";
    case StepStatus::Nonconvex:
      return "nonconvex";
    case StepStatus::SolverFailed:
      return "solver_failed";
    case StepStatus::InvalidState:
      return "invalid_state";
    case StepStatus::InvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

std::string_view to_string(Outcome outcome) noexcept {
  switch (outcome) {
    case Outcome::Converged:
      return "converged";
    case Outcome::Landed:
      return "landed";
    case Outcome::Stopped:
      return "stopped";
    case Outcome::TimeLimit:
      return "time_limit";
    case Outcome::Failed:
      return "failed";
    case Outcome::ConvergedUnsafe:
      return "converged_unsafe";
    case Outcome::LandedUnsafe:
      return "landed_unsafe";
  }
  return "unknown";
}

const StateGroup* SignalLayout::group(std::string_view name) const noexcept {
  for (const auto& g : state_groups)
    if (g.name == name) return &g;
  return nullptr;
}

void StepReport::resize(const SignalLayout& layout) {
  const auto nan = std::numeric_limits<double>::quiet_NaN();
  clf = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(layout.clf.size()), nan);
  delta = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(layout.delta.size()), nan);
  rate = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(layout.rate.size()), nan);
  class_k = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(layout.class_k.size()), nan);
}

}  // namespace hoclbf::sim
