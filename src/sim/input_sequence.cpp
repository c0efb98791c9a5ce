// The open-loop playback law (include/hoclbf/sim/input_sequence.hpp).
#include "hoclbf/sim/input_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace hoclbf::sim {

InputSequenceLaw::InputSequenceLaw(Eigen::VectorXd times, Eigen::MatrixXd inputs,
                                   InputSequenceOptions options, ControlLaw* safety_source)
    : times_(std::move(times)),
      inputs_(std::move(inputs)),
      options_(options),
      safety_source_(safety_source) {
  if (times_.size() < 1 || inputs_.cols() != times_.size() || inputs_.rows() < 1)
    throw std::invalid_argument("InputSequenceLaw: " + std::to_string(times_.size()) +
                                " node times for an input matrix of " +
                                std::to_string(inputs_.rows()) + " x " +
                                std::to_string(inputs_.cols()) + " (one column per node, m >= 1)");
  for (Eigen::Index k = 0; k < times_.size(); ++k) {
    if (!std::isfinite(times_(k)) || (k > 0 && !(times_(k) > times_(k - 1))))
      throw std::invalid_argument(
          "InputSequenceLaw: node times must be finite and strictly "
          "increasing (node " +
          std::to_string(k) + ")");
  }
  if (!inputs_.allFinite())
    throw std::invalid_argument("InputSequenceLaw: the inputs must be finite");
  if (!std::isfinite(options_.sample_offset))
    throw std::invalid_argument("InputSequenceLaw: sample_offset must be finite");
  if (safety_source_ != nullptr) layout_.cbf = safety_source_->layout().cbf;
}

void InputSequenceLaw::input_at(double t, Eigen::VectorXd& u) const noexcept {
  if (u.size() != inputs_.rows()) u.resize(inputs_.rows());
  const Eigen::Index n = times_.size();
  if (!(t > times_(0))) {  // before the first node (and NaN)
    u = inputs_.col(0);
    return;
  }
  if (t >= times_(n - 1)) {
    if (options_.zero_after_end && t > times_(n - 1))
      u.setZero();
    else
      u = inputs_.col(n - 1);
    return;
  }
  // k: the last node with t_k ≤ t (t_0 < t < t_{n−1} here).
  const double* first = times_.data();
  const auto k = static_cast<Eigen::Index>(std::upper_bound(first, first + n, t) - first) - 1;
  if (options_.hold == InputHold::ZeroOrder) {
    u = inputs_.col(k);
    return;
  }
  const double w = (t - times_(k)) / (times_(k + 1) - times_(k));
  u = (1.0 - w) * inputs_.col(k) + w * inputs_.col(k + 1);
}

void InputSequenceLaw::control(double t, const Eigen::VectorXd&, Eigen::VectorXd& u,
                               StepReport& report) noexcept {
  input_at(t + options_.sample_offset, u);
  report.status = StepStatus::Ok;
  report.message = {};
  report.solver_iterations = 0;
  report.fallback_level = 0;
  report.slack = 0.0;
}

void InputSequenceLaw::safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept {
  if (safety_source_ != nullptr) safety_source_->safety(t, x, h);
}

void InputSequenceLaw::reset(const Eigen::VectorXd& x0) {
  if (safety_source_ != nullptr) safety_source_->reset(x0);
}

int InputSequenceLaw::state_dim() const noexcept {
  return safety_source_ != nullptr ? safety_source_->state_dim() : -1;
}

}  // namespace hoclbf::sim
