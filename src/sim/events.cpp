// Event rules of the closed loop (docs/simulation.md §Events).
#include "hoclbf/sim/events.hpp"

#include <stdexcept>

namespace hoclbf::sim {

EventVerdict EventRule::classify(int index, double /*t*/, const Eigen::VectorXd& /*x*/) const {
  const auto& n = names();
  const std::string name = index >= 0 && static_cast<std::size_t>(index) < n.size()
                               ? n[static_cast<std::size_t>(index)]
                               : std::string("event");
  return {Outcome::Stopped, "event " + name};
}

FunctionEvents::FunctionEvents(std::vector<std::string> names, Evaluate evaluate, Classify classify)
    : names_(std::move(names)), evaluate_(std::move(evaluate)), classify_(std::move(classify)) {
  if (!names_.empty() && !evaluate_)
    throw std::invalid_argument("FunctionEvents: events named but no event function");
  if (!evaluate_) evaluate_ = [](double, const Eigen::VectorXd&, Eigen::VectorXd&) {};
}

EventVerdict FunctionEvents::classify(int index, double t, const Eigen::VectorXd& x) const {
  if (classify_) return classify_(index, t, x);
  return EventRule::classify(index, t, x);
}

}  // namespace hoclbf::sim
