// The dense LDLᵀ kernels of the dense KKT backend (kkt_dense_ldl.hpp): one instantiation per
// reduced size up to kFixedMax, fully unrolled, and one for run-time sizes.
#include "kkt_dense_ldl.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "multiversion.hpp"

namespace hoclbf::conic::detail {

namespace {

// Four doubles as one vector (GCC/Clang vector extension; lowered to SSE2 pairs without AVX).
// Lane-wise arithmetic: each lane performs exactly the scalar operations.
typedef double Vec4 __attribute__((vector_size(32)));
// By reference, not by value: a 32-byte vector passed or returned by value changes the ABI in
// the baseline (non-AVX) build (-Wpsabi).
inline void load4(Vec4& v, const double* p) noexcept {
  __builtin_memcpy(&v, p, sizeof v);
}
inline void store4(double* p, const Vec4& v) noexcept {
  __builtin_memcpy(p, &v, sizeof v);
}

// Compile-time sizes N ≥ 4 use a blocked kernel whose L and U live in the Lt buffer with a
// leading dimension padded to a multiple of four, kPaddedLd (see ldl_factor); the triangular
// solves read L there. Smaller and run-time sizes keep L in M and L row by row in Lt.
template <int FixedN>
constexpr bool kBlockedLdl = FixedN >= 4;
template <int FixedN>
constexpr int kPaddedLd = (FixedN + 3) / 4 * 4;

// Unpivoted LDLᵀ of the lower triangle of M (column-major N×N, read up to 3 entries past its
// end) with dynamic regularisation: expected pivot sign + on the first nx pivots (x block), −
// after. Left-looking: column j of the Schur complement is M(j:, j) − Σ_{k<j} L(j:, k)·U(j, k),
// U(j, k) = L(j, k)·d_k the unscaled entry. Each entry receives the same subtractions in the same
// order (k ascending) as in the right-looking form, whose trailing updates load and store the
// remaining triangle once per column.
// Blocked (kBlockedLdl): column j is accumulated in registers as the aligned blocks of four rows
// that cover [j, N) (rows above j in the first block, and the padding rows, compute values
// nobody reads) and stored as the same blocks, L into Lt[0, ld²) and U into Lt[ld², 2ld²),
// ld = kPaddedLd: every later load of a column is then one whole earlier store, which the CPU
// forwards (blocks that straddle scalar stores of the column before, as unpadded rows of N = 15
// would, stall the forwarding on the critical path of every column). Otherwise U goes into M's
// upper triangle at (k, j), L into M's lower one and row by row into Lt. All perform the same
// operations in the same order.
template <int FixedN>
HOCLBF_CONIC_MULTIVERSION bool ldl_factor(int n_rt, double* M, double* D, double* Dinv, double* Lt,
                                          double* acc, double* pert, const LdlParams& p) noexcept {
  const int N = FixedN > 0 ? FixedN : n_rt;
  const auto pivot = [&](int j, double s_jj, double& inv) {
    double d = s_jj;
    const double sign = j < p.nx ? 1.0 : -1.0;
    if (p.dyn && sign * d <= p.dyn_eps) d = sign * p.dyn_delta;
    if (!std::isfinite(d) || d == 0.0) return false;
    // Replacing the pivot is factoring M + (d − S_jj) e_j e_jᵀ exactly (S the Schur complement).
    pert[j] = d - s_jj;
    D[j] = d;
    inv = 1.0 / d;
    Dinv[j] = inv;
    return true;
  };
  if constexpr (kBlockedLdl<FixedN>) {
    constexpr int LD = kPaddedLd<FixedN>, NB = LD / 4;
    double* Lp = Lt;
    double* Up = Lt + LD * LD;
#pragma GCC unroll 16
    for (int j = 0; j < N; ++j) {
      const double* cj = M + j * N;
      const int t0 = j / 4;
      Vec4 a[NB];
#pragma GCC unroll 4
      for (int t = t0; t < NB; ++t) load4(a[t], cj + 4 * t);
#pragma GCC unroll 16
      for (int k = 0; k < j; ++k) {
        const double u = Up[k * LD + j];  // U(j, k)
        const double* lk = Lp + k * LD;
#pragma GCC unroll 4
        for (int t = t0; t < NB; ++t) {
          Vec4 l;
          load4(l, lk + 4 * t);
          a[t] -= l * u;
        }
      }
      double inv = 0.0;
      if (!pivot(j, a[t0][j % 4], inv)) return false;
#pragma GCC unroll 4
      for (int t = t0; t < NB; ++t) {
        store4(Up + j * LD + 4 * t, a[t]);
        store4(Lp + j * LD + 4 * t, a[t] * inv);
      }
    }
  } else {
    for (int j = 0; j < N; ++j) {
      double* cj = M + j * N;
      for (int i = j; i < N; ++i) acc[i] = cj[i];
      for (int k = 0; k < j; ++k) {
        const double u = cj[k];  // U(j, k), upper triangle
        if constexpr (FixedN == 0) {
          if (u == 0.0) continue;  // sparse columns at larger sizes
        }
        const double* lk = M + k * N;
        for (int i = j; i < N; ++i) acc[i] -= lk[i] * u;
      }
      double inv = 0.0;
      if (!pivot(j, acc[j], inv)) return false;
      for (int i = j + 1; i < N; ++i) {
        M[i * N + j] = acc[i];  // U(i, j)
        cj[i] = acc[i] * inv;
        Lt[i * N + j] = cj[i];
      }
    }
  }
  return true;
}

// v ← L⁻ᵀ D⁻¹ L⁻¹ v (L unit lower in M's strict lower triangle, Lt its rows), for v of doubles
// or of two-lane vectors (two right-hand sides, below). Both sweeps are axpys on contiguous
// memory (a dot-product back substitution on M's columns would be one serial dependency
// chain). L(i, j) lives in the padded L block of Lt (blocked kernel), else in M's
// lower triangle (forward) and in Lt row by row (back substitution).
template <int FixedN, class T>
[[gnu::always_inline]] inline void ldl_sweeps(int n_rt, const double* __restrict M,
                                              const double* __restrict Lt,
                                              const double* __restrict Dinv,
                                              T* __restrict v) noexcept {
  const int N = FixedN > 0 ? FixedN : n_rt;
  constexpr bool kPad = kBlockedLdl<FixedN>;
  constexpr int LD = kPaddedLd<FixedN>;
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) {
    const T vj = v[j];
#pragma GCC unroll 16
    for (int i = j + 1; i < N; ++i) v[i] -= (kPad ? Lt[j * LD + i] : M[j * N + i]) * vj;
  }
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) v[j] *= Dinv[j];
    // Lᵀ v = w by columns of Lᵀ (rows of L): v_j is final, then v_i −= L_ji v_j for i < j.
#pragma GCC unroll 16
  for (int j = N - 1; j > 0; --j) {
    const T vj = v[j];
#pragma GCC unroll 16
    for (int i = 0; i < j; ++i) v[i] -= (kPad ? Lt[i * LD + j] : Lt[j * N + i]) * vj;
  }
}

template <int FixedN>
HOCLBF_CONIC_MULTIVERSION void ldl_solve(int n_rt, const double* __restrict M,
                                         const double* __restrict Lt, const double* __restrict Dinv,
                                         double* __restrict v) noexcept {
  ldl_sweeps<FixedN>(n_rt, M, Lt, Dinv, v);
}

// ldl_solve on two right-hand sides at once: entry i of both is one two-lane vector (v_i, w_i),
// so the unrolled sweep keeps all N pairs in registers (as two separate scalar sets they did not
// fit and spilled) and each operation serves both chains. Each lane receives exactly
// ldl_solve's operations.
typedef double Vec2 __attribute__((vector_size(16)));
template <int FixedN>
HOCLBF_CONIC_MULTIVERSION void ldl_solve2(int n_rt, const double* __restrict M,
                                          const double* __restrict Lt,
                                          const double* __restrict Dinv, double* __restrict v,
                                          double* __restrict w) noexcept {
  if constexpr (FixedN == 0) {
    ldl_sweeps<0>(n_rt, M, Lt, Dinv, v);
    ldl_sweeps<0>(n_rt, M, Lt, Dinv, w);
  } else {
    Vec2 x[FixedN];
#pragma GCC unroll 16
    for (int i = 0; i < FixedN; ++i) x[i] = Vec2{v[i], w[i]};
    ldl_sweeps<FixedN>(FixedN, M, Lt, Dinv, x);
#pragma GCC unroll 16
    for (int i = 0; i < FixedN; ++i) {
      v[i] = x[i][0];
      w[i] = x[i][1];
    }
  }
}

template <int... Ns>
constexpr std::array<LdlFactorFn, sizeof...(Ns)> factor_table(std::integer_sequence<int, Ns...>) {
  return {&ldl_factor<Ns>...};
}
template <int... Ns>
constexpr std::array<LdlSolveFn, sizeof...(Ns)> solve_table(std::integer_sequence<int, Ns...>) {
  return {&ldl_solve<Ns>...};
}
template <int... Ns>
constexpr std::array<LdlSolve2Fn, sizeof...(Ns)> solve2_table(std::integer_sequence<int, Ns...>) {
  return {&ldl_solve2<Ns>...};
}
// Index 0 is the run-time-size kernel; index N ≤ kFixedMax the unrolled one.
constexpr auto kFactorTable = factor_table(std::make_integer_sequence<int, kFixedMax + 1>{});
constexpr auto kSolveTable = solve_table(std::make_integer_sequence<int, kFixedMax + 1>{});
constexpr auto kSolve2Table = solve2_table(std::make_integer_sequence<int, kFixedMax + 1>{});

}  // namespace

LdlKernels ldl_kernels(int N) noexcept {
  const int k = N <= kFixedMax ? N : 0;
  return {kFactorTable[k], kSolveTable[k], kSolve2Table[k]};
}

}  // namespace hoclbf::conic::detail
