// Dense LDLᵀ kernels of the dense KKT backend (kkt_dense.hpp): the unpivoted LDLᵀ with dynamic
// regularisation of the reduced quasi-definite matrix, and its solves with one or two right-hand
// sides. Reduced sizes up to kFixedMax have fully unrolled kernels, larger ones a run-time-size
// kernel; the kernels for a size are picked once, at setup.
//
//   const LdlKernels k = ldl_kernels(N);
//   k.factor(N, M, D, Dinv, Lt, acc, pert, params);  // M: N×N column-major lower triangle
//   k.solve(N, M, Lt, Dinv, v);                      // v ← L⁻ᵀ D⁻¹ L⁻¹ v
//   k.solve2(N, M, Lt, Dinv, v, w);                  // the same for v and w, in one sweep
//
// M must be readable 3 entries past its end and Lt hold max(N², 2·kFixedMaxLd²) entries (the
// blocked kernel's padded L and U); D, Dinv, acc and pert have N entries (kkt_dense_ldl.cpp).
#pragma once

namespace hoclbf::conic::detail {

/// Pivot rules of the dense LDLᵀ (see DenseKkt::factor).
struct LdlParams {
  int nx;  ///< pivots 0..nx−1 expected positive, the rest negative
  bool dyn;
  double dyn_eps, dyn_delta;
};

/// Largest reduced size with a fully unrolled factor/solve kernel: 20 covers the 6-DoF
/// rocket's control step (17 variables with the roll torque) with room for a few more rows.
inline constexpr int kFixedMax = 20;
/// The blocked kernel's leading dimension at kFixedMax (padded to a multiple of four).
inline constexpr int kFixedMaxLd = (kFixedMax + 3) / 4 * 4;

using LdlFactorFn = bool (*)(int, double*, double*, double*, double*, double*, double*,
                             const LdlParams&) noexcept;
using LdlSolveFn = void (*)(int, const double*, const double*, const double*, double*) noexcept;
using LdlSolve2Fn = void (*)(int, const double*, const double*, const double*, double*,
                             double*) noexcept;

struct LdlKernels {
  LdlFactorFn factor;  ///< false when a pivot is zero or not finite after regularisation
  LdlSolveFn solve;
  LdlSolve2Fn solve2;
};

/// The kernels for reduced size N: the unrolled ones for N ≤ kFixedMax, else the run-time-size
/// ones.
LdlKernels ldl_kernels(int N) noexcept;

}  // namespace hoclbf::conic::detail
