// SCvx-like sparse SOCP: K nodes of a discretised double integrator with 14 states and 3
// inputs, virtual controls ν with an ℓ₁ penalty (epigraph rows), a trust-region penalty, and
// per node: ‖T‖ ≤ σ_k (SOC 4), gimbal cos δ‖T‖ ≤ T_z (SOC 4), glide slope (SOC 3), rate SOC,
// speed ‖v‖ ≤ 3 (SOC 4) and an attitude bound (SOC 5). Sizes are chosen to land near 2,300
// variables and 300 cones. The initial state lies inside every cone and the virtual controls
// keep the dynamics satisfiable, so the program is feasible. Its equilibrated P is 1e-6 on
// the states and inputs and 0 on 1,450 of the 2,300 variables: the case that made the sparse
// backend's x-block regularisation relative to P (kkt_sparse.cpp, docs/conic.md).
//
//   solver.setup(hoclbf::gen::scvx_sized_problem());  // n = 2,300, m = 3,350, 302 cones
#pragma once

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::gen {

/// Deterministic (own generator); the same program on every call.
conic::Problem scvx_sized_problem();

}  // namespace hoclbf::gen
