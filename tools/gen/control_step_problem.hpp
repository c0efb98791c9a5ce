// Random, always-feasible instances of the per-step HOCLBF program (docs/method.md §4, §8):
// variables x = [T(3), τ, δ(4), c(4), p(3)], objective TᵀT + δᵀQδ − Σc − Σp,
// 4 CLF-like rows in (T, δ, c), 3 CBF-like rows in (T, τ, p), boxes on c and p, T_z ≥ T_min,
// τ ≤ T_max, and the cones ‖T‖ ≤ τ, cos20°‖T‖ ≤ T_z. Every instance is built around a known
// strictly feasible point, so every instance is feasible; the sparsity pattern is the same for
// every seed (update-path tests and benchmarks rely on it).
//
//   auto inst = hoclbf::gen::control_step_problem(seed);
//   solver.setup(inst.problem);                 // or update_* with inst.problem's values
//   // inst.feasible_point satisfies A x + s = b with s strictly inside K
#pragma once

#include <cstdint>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::gen {

struct ControlStepInstance {
  conic::Problem problem;
  Eigen::VectorXd feasible_point;  ///< strictly feasible x used to build b
};

inline constexpr int kControlStepVariables = 15;
inline constexpr int kControlStepRows = 31;

/// Deterministic on every platform (own uniform generator, no std distributions).
ControlStepInstance control_step_problem(std::uint64_t seed);

}  // namespace hoclbf::gen
