// hoclbf::control::Program — the immutable part of a controller: the system, the CLF/CBF
// specs, the input limits and settings (validated), the relative-degree check, and the
// per-step conic program's layout and sparsity pattern (docs/control.md §Program and
// workspace). One Program is shared by any number of Controllers (workspaces: derivative
// engine, planners, solver, result), e.g. one per thread or per grid cell.
//
// Usage:
//   auto program = hoclbf::control::Program::build(sys, clfs, cbfs, limits, settings, x0);
//   hoclbf::control::Controller a(program), b(program);   // independent workspaces
//   std::thread t1([&] { a.step(0.0, x1); }), t2([&] { b.step(0.0, x2); });
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "hoclbf/control/controller_specs.hpp"
#include "hoclbf/control/system.hpp"

namespace hoclbf::conic {
struct Problem;
}  // namespace hoclbf::conic

namespace hoclbf::control {

class Program {
 public:
  /// Validates everything, checks relative degrees at x_nominal and random states around it
  /// and builds the program's structure. Throws SetupError naming the field.
  static std::shared_ptr<const Program> build(System system, std::vector<ClfSpec> clfs,
                                              std::vector<CbfSpec> cbfs, InputLimits limits,
                                              ControllerSettings settings,
                                              const Eigen::VectorXd& x_nominal);
  ~Program();
  Program(const Program&) = delete;
  Program& operator=(const Program&) = delete;

  const System& system() const noexcept;
  const std::vector<ClfSpec>& clfs() const noexcept;  ///< targets filled in (zero if empty)
  const std::vector<CbfSpec>& cbfs() const noexcept;
  const InputLimits& limits() const noexcept;           ///< linear rows padded to m_u
  const ControllerSettings& settings() const noexcept;  ///< H filled in (identity if empty)
  const ProgramLayout& layout() const noexcept;
  /// The program as set up (placeholder values in the state-dependent entries).
  const conic::Problem& pattern() const noexcept;

  struct Data;  ///< the implementation's view (src/control/controller_impl.hpp)
  const Data& data() const noexcept { return *d_; }

 private:
  Program();
  std::unique_ptr<Data> d_;
};

}  // namespace hoclbf::control
