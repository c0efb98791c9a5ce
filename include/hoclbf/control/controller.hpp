// hoclbf::control::Controller — the per-step HOCLBF program (docs/method.md §4) built on
// hoclbf::conic, with the PID planner (§5), the Theorem-1 convexity check (§1) and
// diagnostics. Full guide: docs/control.md.
//
// Usage (double integrator ṗ = v, v̇ = u; full example in docs/control.md):
//   ClfSpec clf;  clf.name = "position";  clf.relative_degree = 2;  clf.group_dim = 1;
//   clf.group = VectorField([](const auto& x, auto& s) { s(0) = x(0); });
//   clf.target = Eigen::VectorXd::Zero(1);
//   CbfSpec cbf;  cbf.name = "wall";  cbf.relative_degree = 2;
//   cbf.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
//   Controller ctrl(sys, {clf}, {cbf}, InputLimits{}.box(0, -1.0, 1.0), {}, x0);
//   const StepResult& r = ctrl.step(t, x);                  // allocation-free, noexcept
//   if (is_solved(r.status)) apply(r.u); else log(r.message);
//
// Construction does all allocation and validation (throws SetupError naming the field),
// including the relative-degree check of every CLF/CBF at sample states. step() only writes
// numbers into the fixed program (solver.update_* + solve) and never throws. The immutable
// part (specs, layout, pattern) is a shared Program (program.hpp); a Controller is one
// workspace of it, so several threads can step copies of one program.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "hoclbf/control/controller_specs.hpp"
#include "hoclbf/control/program.hpp"

namespace hoclbf::control {

class Controller;

/// A source of per-step references (docs/control.md §Per-step references): consulted at the
/// start of every step whose state is valid, before any row is built. It may set CLF targets
/// (Controller::set_target), the tracking reference u_ref (set_reference_input) and which CBF
/// rows are enforced (set_cbf_active) — e.g. a guidance law. Must not allocate or throw.
class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  virtual void update(double t, const Eigen::VectorXd& x, Controller& controller) noexcept = 0;
  /// Called by Controller::reset(x0) before a run (e.g. to decide a latch from x0).
  virtual void reset(const Eigen::VectorXd& /*x0*/, Controller& /*controller*/) noexcept {}
  /// Work before the step at (t, x), off its critical path (e.g. an online planner): the
  /// closed loop calls it through sim::ControlLaw::prepare outside the step's timing. May
  /// allocate; must not throw.
  virtual void prepare(double /*t*/, const Eigen::VectorXd& /*x*/) noexcept {}
};

/// A workspace of a Program: derivative engine, planners, the program's values, the solver
/// and the step result. step() is allocation-free and never throws.
class Controller {
 public:
  /// Program::build(...) and a workspace of it. Throws SetupError.
  Controller(System system, std::vector<ClfSpec> clfs, std::vector<CbfSpec> cbfs,
             InputLimits limits, ControllerSettings settings, const Eigen::VectorXd& x_nominal);
  /// A new workspace of a shared program (sets up its own solver; allocates).
  explicit Controller(std::shared_ptr<const Program> program);
  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;

  /// One control step at time t and state x. Allocation-free, never throws.
  const StepResult& step(double t, const Eigen::VectorXd& x) noexcept;
  const StepResult& result() const noexcept;

  /// Planner state (integrals, previous errors) back to the start.
  void reset() noexcept;
  /// reset(), then the reference source's reset with the run's initial state.
  void reset(const Eigen::VectorXd& x0) noexcept;
  /// Installs the per-step reference source (replacing any earlier one; nullptr removes it).
  void set_reference_source(std::unique_ptr<ReferenceSource> source) noexcept;
  ReferenceSource* reference_source() const noexcept;
  /// Switches CBF k's row on or off without changing the program's sparsity pattern: an
  /// inactive row is 0 ≤ 1 (its p̃ cost 0, its p̃ and margin reported NaN). False when k is
  /// out of range. Every CBF starts as CbfSpec::active says.
  bool set_cbf_active(int cbf, bool active) noexcept;
  bool cbf_active(int cbf) const noexcept;
  /// New final target s_f of CLF i; false (no change) when i or the size is wrong.
  bool set_target(int clf, const Eigen::VectorXd& s_f) noexcept;
  /// New tracking reference (size m_u); false when the size is wrong.
  bool set_reference_input(const Eigen::VectorXd& u_ref) noexcept;

  int clf_index(std::string_view name) const;  ///< −1 if absent
  int cbf_index(std::string_view name) const;
  const std::vector<ClfSpec>& clfs() const;
  const std::vector<CbfSpec>& cbfs() const;
  const System& system() const;
  const ControllerSettings& settings() const;
  const ProgramLayout& layout() const;
  /// The program of the latest step, as given to the solver (for JSON dumps / re-solves).
  const conic::Problem& problem() const;
  const conic::Solver& solver() const;
  const std::shared_ptr<const Program>& program() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoclbf::control
