// hoclbf::sim::Plant — the TRUE dynamics of a closed loop, apart from the control law's model
// (docs/simulation.md §Plant). A plant has its own parameters, so a plant built from the same
// model as the controller but with other numbers is the model-mismatch case; an external
// disturbance d (forces, torques, …: the plant names its channels) enters every evaluation.
//
// Usage (a plant of your own):
//   class Cart final : public hoclbf::sim::Plant {
//    public:
//     Cart() { layout_ = {.state = {"p", "v"}, .input = {"F"}, .disturbance = {"F_wind"}}; }
//     const PlantLayout& layout() const noexcept override { return layout_; }
//     void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
//                   const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept override {
//       xdot(0) = x(1);  xdot(1) = (u(0) + (d.size() ? d(0) : 0.0)) / mass_;
//     }
//    private:  PlantLayout layout_;  double mass_ = 1.05;   // the true mass
//   };
//
// Or from any model struct with dynamics(x, u, xdot) (ModelPlant), or from a control::System
// ẋ = f(x) + B(x) w(u) (SystemPlant). Every method called while stepping must not allocate and
// must not throw; the output vectors arrive presized.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hoclbf/control/system.hpp"
#include "hoclbf/sim/signals.hpp"

namespace hoclbf::sim {

/// The names a plant gives its signals.
struct PlantLayout {
  std::vector<std::string> state{};        ///< one name per state entry
  std::vector<StateGroup> state_groups{};  ///< empty → one group per state entry
  std::vector<std::string> input{};        ///< one name per input entry
  std::vector<std::string> disturbance{};  ///< external disturbance channels (may be empty)
};

/// Checks a layout (names sized, groups covering the state in order) and fills empty groups;
/// throws std::invalid_argument naming the problem.
void validate(PlantLayout& layout, int state_dim, int input_dim);

class Plant {
 public:
  virtual ~Plant() = default;
  virtual const PlantLayout& layout() const noexcept = 0;
  /// ẋ = F(t, x, u, d) with u held over the control period (zero-order hold). d has one entry
  /// per layout().disturbance channel, or is EMPTY when the loop has no disturbance source.
  virtual void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                        const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept = 0;
  /// Called after each control period's propagation, e.g. to renormalise a quaternion.
  virtual void project_state(Eigen::VectorXd& /*x*/) noexcept {}
};

/// A plant from a model struct with `void dynamics(const VectorXd& x, const VectorXd& u,
/// VectorXd& xdot) const`, and optionally `void add_disturbance(const VectorXd& x, const
/// VectorXd& d, VectorXd& xdot) const` (d: the layout's disturbance channels) and `void
/// project_state(VectorXd& x) const`. The model is a copy with its own parameters.
template <class Model>
class ModelPlant final : public Plant {
 public:
  ModelPlant(Model model, PlantLayout layout, int state_dim, int input_dim)
      : model_(std::move(model)), layout_(std::move(layout)) {
    validate(layout_, state_dim, input_dim);
    if constexpr (!kHasDisturbance) {
      if (!layout_.disturbance.empty())
        throw std::invalid_argument(
            "ModelPlant: disturbance channels named but the model has no add_disturbance()");
    }
  }
  const PlantLayout& layout() const noexcept override { return layout_; }
  void dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept override {
    model_.dynamics(x, u, xdot);
    if constexpr (kHasDisturbance) {
      if (d.size() != 0) model_.add_disturbance(x, d, xdot);
    }
  }
  void project_state(Eigen::VectorXd& x) noexcept override {
    if constexpr (requires(const Model& m, Eigen::VectorXd& y) { m.project_state(y); })
      model_.project_state(x);
  }
  const Model& model() const noexcept { return model_; }

 private:
  static constexpr bool kHasDisturbance =
      requires(const Model& m, const Eigen::VectorXd& y, Eigen::VectorXd& dy) {
    m.add_disturbance(y, y, dy);
  };
  Model model_;
  PlantLayout layout_;
};

/// A plant from a control::System: ẋ = f(x) + B(x) w(u) + E(x) d (docs/method.md §1), with
/// an optional disturbance matrix E(x) (n × layout().disturbance.size()).
class SystemPlant final : public Plant {
 public:
  using DisturbanceMatrix = std::function<void(const Eigen::VectorXd&, Eigen::MatrixXd&)>;
  /// Validates the names against the system's dimensions (std::invalid_argument).
  SystemPlant(control::System system, PlantLayout layout, DisturbanceMatrix E = {});
  const PlantLayout& layout() const noexcept override { return layout_; }
  void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept override;
  /// Optional state projection after each control period.
  std::function<void(Eigen::VectorXd&)> project;
  void project_state(Eigen::VectorXd& x) noexcept override {
    if (project) project(x);
  }
  const control::System& system() const noexcept { return system_; }

 private:
  control::System system_;
  PlantLayout layout_;
  DisturbanceMatrix E_;
  Eigen::VectorXd f_, w_;
  Eigen::MatrixXd B_, E_buf_;
};

}  // namespace hoclbf::sim
