// hoclbf::sim::InputSequenceLaw — an open-loop control law: a planned input sequence given at
// node times, played back whatever the state (an SCvx plan flown through the true plant,
// docs/campaigns.md §SCvx).
//
// u(t) between nodes t_k ≤ t < t_{k+1} is the first-order hold (linear interpolation of u_k
// and u_{k+1}, as SCvx assumes) or the zero-order hold u_k; before the first node the first
// input, from the last node on the last input (or zero: a plan that ends at touchdown cuts
// the engine there). The closed loop calls control(t) at each control
// step and holds the value over the control period; control(t) returns u(t + sample_offset),
// so sample_offset = dt/2 makes each held value the mean of a linear plan over its period.
//
// The law has no CLFs; its safety functions are those of an optional `safety_source` law (not
// owned), evaluated on the true state like any law's, so a playback is judged by the same
// safety functions as the controller it is compared with. reset(x0) resets that law too
// (e.g. the rocket controller's glide-slope latch, decided from x0; the source is never
// stepped, so a latch it would switch on later stays as reset() left it).
//
// Usage:
//   hoclbf::sim::InputSequenceLaw plan(t_nodes, U_nodes);          // U: m × N, t: N increasing
//   hoclbf::sim::InputSequenceLaw judged(t_nodes, U_nodes, {.sample_offset = 0.5 * dt,
//                                        .zero_after_end = true}, sc.parts.law.get());
//   loop.setup({&plant, &judged, &events, &disturbance, &sensing}, settings, x0);
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "hoclbf/sim/control_law.hpp"

namespace hoclbf::sim {

enum class InputHold : std::uint8_t {
  FirstOrder,  ///< linear interpolation between nodes (SCvx's discretisation)
  ZeroOrder,   ///< u_k held until t_{k+1}
};

struct InputSequenceOptions {
  InputHold hold = InputHold::FirstOrder;
  double sample_offset = 0.0;   ///< control(t) plays u(t + sample_offset); finite
  bool zero_after_end = false;  ///< u = 0 from the last node on (else the last input)
};

class InputSequenceLaw final : public ControlLaw {
 public:
  /// times: N ≥ 1 finite, strictly increasing node times; inputs: m × N, finite. Throws
  /// std::invalid_argument naming the problem.
  InputSequenceLaw(Eigen::VectorXd times, Eigen::MatrixXd inputs, InputSequenceOptions options = {},
                   ControlLaw* safety_source = nullptr);

  const LawLayout& layout() const noexcept override { return layout_; }
  /// u = the plan at t + sample_offset; report Ok. Allocation-free.
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& report) noexcept override;
  void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override;
  void reset(const Eigen::VectorXd& x0) override;
  int state_dim() const noexcept override;
  int input_dim() const noexcept override { return static_cast<int>(inputs_.rows()); }

  /// The plan at time t into u (resized only if its size differs). Allocation-free for a
  /// u of size m.
  void input_at(double t, Eigen::VectorXd& u) const noexcept;
  const InputSequenceOptions& options() const noexcept { return options_; }

 private:
  Eigen::VectorXd times_;
  Eigen::MatrixXd inputs_;
  InputSequenceOptions options_;
  ControlLaw* safety_source_;
  LawLayout layout_;
};

}  // namespace hoclbf::sim
