// hoclbf::sim::ControlLaw — what the closed loop asks of a controller: the state estimate and
// time in, an input and a step report out (docs/simulation.md §Control law). Any
// control::Controller plugs in through sim::ControllerLaw (controller_law.hpp); a law of your
// own implements this interface and needs nothing of the conic solver.
//
// Usage:
//   class Proportional final : public hoclbf::sim::ControlLaw {
//    public:
//     const LawLayout& layout() const noexcept override { return layout_; }
//     void control(double, const Eigen::VectorXd& x, Eigen::VectorXd& u,
//                  StepReport& r) noexcept override { u = -2.0 * x;  r.status = StepStatus::Ok; }
//    private:  LawLayout layout_;   // no CLF/CBF columns
//   };
//
// control() must not allocate and must not throw; the report's vectors arrive sized from the
// layout. A law that solves a conic program can also offer it for dumps (ProgramSource).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "hoclbf/sim/signals.hpp"

namespace hoclbf::conic {
struct Problem;
struct Settings;
}  // namespace hoclbf::conic

namespace hoclbf::sim {

/// The columns a control law reports each step.
struct LawLayout {
  std::vector<std::string> clf;      ///< CLF values V_i (report.clf), δ_i and c_i per CLF
  std::vector<std::string> cbf;      ///< safety functions h_k (safety())
  std::vector<std::string> class_k;  ///< class-K coefficients (report.class_k)
};

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  virtual const LawLayout& layout() const noexcept = 0;

  /// One control step at time t from the state estimate x: writes u and the report.
  virtual void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                       StepReport& report) noexcept = 0;

  /// h_k(x) of every safety function of layout().cbf, evaluated on the TRUE state at control
  /// steps and integrator sub-steps; h ≥ 0 is safe. The default has none.
  virtual void safety(double /*t*/, const Eigen::VectorXd& /*x*/, Eigen::VectorXd& /*h*/) noexcept {
  }

  /// The state and input dimensions the law expects, checked against the plant at setup;
  /// −1 accepts any.
  virtual int state_dim() const noexcept { return -1; }
  virtual int input_dim() const noexcept { return -1; }

  /// Called once before a run with its initial state (planner integrators, latches).
  virtual void reset(const Eigen::VectorXd& /*x0*/) {}
  /// Called before every control() with the same time and state estimate, outside the
  /// step's timing: work beside the control step (an online trajectory planner). May
  /// allocate; must not throw. The default does nothing.
  virtual void prepare(double /*t*/, const Eigen::VectorXd& /*x*/) noexcept {}

  /// The latest control step's explanation of a failure; valid until the next step.
  virtual std::string_view latest_message() const noexcept { return {}; }
};

/// Optional capability of a control law that solves a conic program each step: the program
/// of the latest step and its solver settings, for dumping a failed step as a `hoclbf solve`
/// file. Found with dynamic_cast.
class ProgramSource {
 public:
  virtual ~ProgramSource() = default;
  virtual const conic::Problem& latest_program() const noexcept = 0;
  virtual const conic::Settings& latest_program_settings() const noexcept = 0;
};

}  // namespace hoclbf::sim
