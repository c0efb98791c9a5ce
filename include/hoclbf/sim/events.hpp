// hoclbf::sim::EventRule — scalar event functions g_j(t, x) of the true state, located inside
// the integrator sub-step where one crosses to ≤ 0 (ground contact, arrival), and what each
// means when it ends a run (docs/simulation.md §Events).
//
// Usage:
//   hoclbf::sim::FunctionEvents ground({"ground"},
//       [](double, const Eigen::VectorXd& x, Eigen::VectorXd& g) { g(0) = x(0); },
//       [](int, double, const Eigen::VectorXd& x) {
//         return hoclbf::sim::EventVerdict{hoclbf::sim::Outcome::Landed, "touchdown"}; });
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "hoclbf/sim/signals.hpp"

namespace hoclbf::sim {

class EventRule {
 public:
  virtual ~EventRule() = default;
  virtual const std::vector<std::string>& names() const noexcept = 0;
  /// g_j(t, x) for every event (g presized to names().size()); allocation-free.
  virtual void evaluate(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept = 0;
  /// What event `index` firing at (t, x) means; the default: the run "stopped".
  virtual EventVerdict classify(int index, double t, const Eigen::VectorXd& x) const;
};

/// An event rule from callables (classify may be empty: every event then "stopped").
class FunctionEvents final : public EventRule {
 public:
  using Evaluate = std::function<void(double, const Eigen::VectorXd&, Eigen::VectorXd&)>;
  using Classify = std::function<EventVerdict(int, double, const Eigen::VectorXd&)>;
  /// Throws std::invalid_argument when names are given without an evaluate function.
  FunctionEvents(std::vector<std::string> names, Evaluate evaluate, Classify classify = {});
  const std::vector<std::string>& names() const noexcept override { return names_; }
  void evaluate(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept override {
    evaluate_(t, x, g);
  }
  EventVerdict classify(int index, double t, const Eigen::VectorXd& x) const override;

 private:
  std::vector<std::string> names_;
  Evaluate evaluate_;
  Classify classify_;
};

}  // namespace hoclbf::sim
