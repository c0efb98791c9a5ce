#include "kkt_dense.hpp"

#include "cones.hpp"
#include "multiversion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace hoclbf::conic::detail {

namespace {
// NaN-propagating: std::max(r, NaN) would return r and let a NaN residual pass as converged.
// The max is branch-free; the sum of |v_i| is NaN exactly when some v_i is.
// Four lanes of maxima and sums: neither the maximum nor whether a sum is NaN depends on the
// order of the entries, and four chains of additions are a quarter as long as one.
double inf_norm(const double* __restrict v, int len) noexcept {
  double r[4] = {0.0, 0.0, 0.0, 0.0}, sum[4] = {0.0, 0.0, 0.0, 0.0};
  int i = 0;
  for (; i + 4 <= len; i += 4)
    for (int l = 0; l < 4; ++l) {
      const double a = std::abs(v[i + l]);
      r[l] = a > r[l] ? a : r[l];
      sum[l] += a;
    }
  for (; i < len; ++i) {
    const double a = std::abs(v[i]);
    r[0] = a > r[0] ? a : r[0];
    sum[0] += a;
  }
  const double total = (sum[0] + sum[1]) + (sum[2] + sum[3]);
  const double m01 = r[1] > r[0] ? r[1] : r[0], m23 = r[3] > r[2] ? r[3] : r[2];
  return std::isnan(total) ? total : (m23 > m01 ? m23 : m01);
}

// Σ 0·v_i is 0 when every v_i is finite and NaN otherwise (0·±∞ = NaN), in four lanes: one
// chain of dependent additions was latency-bound (three calls per IPM iteration).
bool all_finite(const double* __restrict v, int len) noexcept {
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  int i = 0;
  for (; i + 4 <= len; i += 4)
    for (int l = 0; l < 4; ++l) acc[l] += 0.0 * v[i + l];
  for (; i < len; ++i) acc[0] += 0.0 * v[i];
  return (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0;
}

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
// order (k ascending) as in the right-looking form, whose trailing updates loaded and stored the
// remaining triangle once per column.
// Blocked (kBlockedLdl): column j is accumulated in registers as the aligned blocks of four rows
// that cover [j, N) (rows above j in the first block, and the padding rows, compute values
// nobody reads) and stored as the same blocks, L into Lt[0, ld²) and U into Lt[ld², 2ld²),
// ld = kPaddedLd: every later load of a column is then one whole earlier store, which the CPU
// forwards (with rows of N = 15 the blocks straddled the scalar stores of the column before, a
// forwarding stall on the critical path of every column). Otherwise U goes into M's upper
// triangle at (k, j), L into M's lower one and row by row into Lt. All perform the same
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
// memory (a dot-product back substitution on M's columns measured slower: one serial
// dependency chain). L(i, j) lives in the padded L block of Lt (blocked kernel), else in M's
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
constexpr std::array<DenseKkt::FactorFn, sizeof...(Ns)> factor_table(
    std::integer_sequence<int, Ns...>) {
  return {&ldl_factor<Ns>...};
}
template <int... Ns>
constexpr std::array<DenseKkt::SolveFn, sizeof...(Ns)> solve_table(
    std::integer_sequence<int, Ns...>) {
  return {&ldl_solve<Ns>...};
}
template <int... Ns>
constexpr std::array<DenseKkt::Solve2Fn, sizeof...(Ns)> solve2_table(
    std::integer_sequence<int, Ns...>) {
  return {&ldl_solve2<Ns>...};
}
// Index 0 is the run-time-size kernel; index N ≤ kFixedMax the unrolled one.
constexpr auto kFactorTable = factor_table(std::make_integer_sequence<int, kFixedMax + 1>{});
constexpr auto kSolveTable = solve_table(std::make_integer_sequence<int, kFixedMax + 1>{});
constexpr auto kSolve2Table = solve2_table(std::make_integer_sequence<int, kFixedMax + 1>{});

// A reduced answer whose K₀ residual is below this (relative to 1 + ‖rhs‖∞) is kept even when
// refinement stopped short of its tolerance: the IPM absorbs such errors, and switching factors
// for some solves of an iteration but not others perturbs the path. Measured on the 10,000
// control-step instances and the CVXOPT dense suite, with ε on the x block: any switch point in
// [1e-8, 1e-4] solved all of them, 1e-9 and tighter stalled 1–2 control steps, never switching
// stalled 3 LPs. Without ε on the x block (factor()), 1e-6 left 2 of the 10,000 almost_solved
// (the constant solve [−q; b] of the last iterations refines only to ~1e-7); 1e-8 solves all.
constexpr double kFullFallbackResidual = 1e-8;

// See DenseKkt::factor: a reduced solve whose estimated relative error is below this skips the
// K₀ residual check (the check costs as much as the solve itself). Measured with 1e-10 instead:
// one of the 10,000 control steps ended almost_solved.
constexpr double kSkipRefine = 1e-12;

// The dense backend keeps refining while a step at least halves the K₀ residual, even when
// Settings asks to stop earlier (default 5): without ε on the reduced x block, the constant
// solve [−q; b] of the last iterations converges slowly, and stopping at 5 left 1 of 10,000
// control steps almost_solved. (The sparse backend keeps the setting: at 2 one CVXOPT sparse
// SOCP ended almost_solved.)
constexpr double kDenseStopRatio = 2.0;

// refined_full_solve's reduced_norm when there is no reduced answer to compare with.
constexpr double kNoReducedAnswer = std::numeric_limits<double>::infinity();

}  // namespace

KktStatus DenseKkt::setup(const SparseMatrix& P, const SparseMatrix& A, const ConeLayout& layout,
                          const KktSettings& settings) {
  if (!P.isCompressed() || !A.isCompressed()) return KktStatus::SetupError;
  P_ = &P;
  A_ = &A;
  layout_ = &layout;
  settings_ = settings;
  n_ = static_cast<int>(A.cols());
  m_ = static_cast<int>(A.rows());
  if (P.rows() != n_ || P.cols() != n_ || layout.m != m_) return KktStatus::SetupError;

  eq_rows_.clear();
  nn_rows_.clear();
  for (std::size_t c = 0; c < layout.cones.size(); ++c) {
    const int off = layout.offsets[c];
    for (int i = 0; i < layout.cones[c].dim; ++i) {
      if (layout.cones[c].type == ConeType::Zero) eq_rows_.push_back(off + i);
      if (layout.cones[c].type == ConeType::Nonnegative) nn_rows_.push_back(off + i);
    }
  }
  nn_ranges_.clear();
  for (std::size_t c = 0; c < layout.cones.size(); ++c) {
    if (layout.cones[c].type != ConeType::Nonnegative) continue;
    nn_ranges_.push_back(layout.offsets[c]);
    nn_ranges_.push_back(layout.offsets[c] + layout.cones[c].dim);
  }
  neq_ = static_cast<int>(eq_rows_.size());
  N_ = n_ + neq_;
  factor_fn_ = kFactorTable[N_ <= kFixedMax ? N_ : 0];
  solve_fn_ = kSolveTable[N_ <= kFixedMax ? N_ : 0];
  solve2_fn_ = kSolve2Table[N_ <= kFixedMax ? N_ : 0];

  // CSR structure of A; columns within a row come out sorted because we sweep columns in order.
  const int nnz = static_cast<int>(A.nonZeros());
  row_ptr_.assign(m_ + 1, 0);
  for (int k = 0; k < nnz; ++k) ++row_ptr_[A.innerIndexPtr()[k] + 1];
  for (int i = 0; i < m_; ++i) row_ptr_[i + 1] += row_ptr_[i];
  col_idx_.assign(nnz, 0);
  row_val_.assign(nnz, 0.0);
  csc_to_csr_.assign(nnz, 0);
  std::vector<int> fill(row_ptr_.begin(), row_ptr_.end() - 1);
  for (int j = 0; j < n_; ++j) {
    for (int k = A.outerIndexPtr()[j]; k < A.outerIndexPtr()[j + 1]; ++k) {
      const int pos = fill[A.innerIndexPtr()[k]]++;
      col_idx_[pos] = j;
      csc_to_csr_[k] = pos;
    }
  }

  p_diagonal_ = is_diagonal(P);
  csr_rows_.setup(row_ptr_.data(), m_);
  csc_cols_.setup(A.outerIndexPtr(), n_);

  // Nonnegative rows' contributions Σ h_i⁻¹ a_i a_iᵀ to the lower triangle of M, grouped by
  // target entry so that factor() accumulates each entry in a register and stores it once
  // (scattering row by row stalled on store-to-load forwarding: consecutive rows hit the same
  // entries).
  {
    struct Pair {
      int target, row, p, q;
    };
    std::vector<Pair> pairs;
    for (int i : nn_rows_)
      for (int p = row_ptr_[i]; p < row_ptr_[i + 1]; ++p)
        for (int q = p; q < row_ptr_[i + 1]; ++q)
          pairs.push_back({col_idx_[p] * N_ + col_idx_[q], i, p, q});
    std::stable_sort(pairs.begin(), pairs.end(),
                     [](const Pair& a, const Pair& b) { return a.target < b.target; });
    // Groups of one product first, then the rest (each group keeps its products in row order,
    // so every entry of M receives the same additions in the same order). Single-product groups
    // are most of them in control programs (44 of 61 on the control step, 57 of 75 on the rocket).
    {
      std::vector<std::vector<Pair>> groups;
      for (std::size_t e = 0; e < pairs.size(); ++e) {
        if (e == 0 || pairs[e].target != pairs[e - 1].target) groups.emplace_back();
        groups.back().push_back(pairs[e]);
      }
      std::stable_partition(groups.begin(), groups.end(),
                            [](const std::vector<Pair>& g) { return g.size() == 1; });
      pair_singles_ = 0;
      pairs.clear();
      for (const auto& g : groups) {
        pair_singles_ += g.size() == 1;
        pairs.insert(pairs.end(), g.begin(), g.end());
      }
    }
    pair_row_.clear();
    pair_p_.clear();
    pair_q_.clear();
    // Group g spans [pair_group_ptr_[g], pair_group_ptr_[g + 1]) and adds into M[pair_target_[g]].
    pair_group_ptr_.clear();
    pair_target_.clear();
    for (std::size_t e = 0; e < pairs.size(); ++e) {
      if (e == 0 || pairs[e].target != pairs[e - 1].target) {
        pair_group_ptr_.push_back(static_cast<int>(e));
        pair_target_.push_back(pairs[e].target);
      }
      pair_row_.push_back(pairs[e].row);
      pair_p_.push_back(pairs[e].p);
      pair_q_.push_back(pairs[e].q);
    }
    pair_group_ptr_.push_back(static_cast<int>(pairs.size()));
    pair_prod_.assign(pairs.size(), 0.0);
  }

  // Column support of each SOC block (sorted union of its rows' columns).
  col_slot_.assign(n_, -1);
  soc_supp_ptr_.assign(layout.num_soc + 1, 0);
  soc_supp_.clear();
  int max_dim = 0, max_supp = 0;
  for (int k = 0; k < layout.num_soc; ++k) {
    std::vector<char> used(n_, 0);
    for (int r = layout.soc_row[k]; r < layout.soc_row[k] + layout.soc_dim[k]; ++r)
      for (int p = row_ptr_[r]; p < row_ptr_[r + 1]; ++p) used[col_idx_[p]] = 1;
    for (int j = 0; j < n_; ++j)
      if (used[j]) soc_supp_.push_back(j);
    soc_supp_ptr_[k + 1] = static_cast<int>(soc_supp_.size());
    max_dim = std::max(max_dim, layout.soc_dim[k]);
    max_supp = std::max(max_supp, soc_supp_ptr_[k + 1] - soc_supp_ptr_[k]);
  }
  B_.setZero(std::max(max_dim, 1), std::max(max_supp, 1));
  soc_A_off_.assign(layout.num_soc + 1, 0);
  for (int k = 0; k < layout.num_soc; ++k)
    soc_A_off_[k + 1] =
        soc_A_off_[k] + static_cast<int>(B_.rows()) * (soc_supp_ptr_[k + 1] - soc_supp_ptr_[k]);
  soc_A_dense_.assign(std::max(soc_A_off_[layout.num_soc], 1), 0.0);

  h_.assign(m_, 1.0);
  hinv_.assign(m_, 1.0);
  eta2_.assign(layout.num_soc, 1.0);
  eta_.assign(layout.num_soc, 1.0);
  inv_eta_.assign(layout.num_soc, 1.0);
  inv_1pw0_.assign(layout.num_soc, 0.5);
  w_.assign(layout.soc_w_size, 0.0);
  soc_H_.assign(layout.soc_dense_size, 0.0);

  // The blocked factor kernel reads up to 3 entries past M and keeps L and U in Lt with a
  // padded leading dimension (≤ 16 for N ≤ kFixedMax): 2·16² entries.
  M_.setZero(N_ * N_ + 4);
  P_image_.setZero(N_, N_);
  Lt_.setZero(std::max(N_ * N_, 2 * 16 * 16));
  D_.setZero(N_);
  Dinv_.setZero(N_);
  y_.setZero(N_);
  tmp_col_.setZero(N_);
  tmp_m_.setZero(m_);
  pert_.setZero(N_);
  red_cor_.setZero(N_);
  t_eq_.setZero(m_);
  y2_.setZero(N_);
  tmp_m2_.setZero(m_);
  t_eq2_.setZero(m_);
  res_x_.setZero(n_);
  res_z_.setZero(m_);
  cor_x_.setZero(n_);
  cor_z_.setZero(m_);
  try_x_.setZero(n_);
  try_z_.setZero(m_);
  try_rx_.setZero(n_);
  try_rz_.setZero(m_);
  K_.setZero(n_ + m_, n_ + m_);
  piv_.assign(n_ + m_, 0);
  full_v_.setZero(n_ + m_);
  alt_x_.setZero(n_);
  alt_z_.setZero(m_);
  full_ready_ = false;
  factored_ = false;
  return update_values();
}

KktStatus DenseKkt::update_values() noexcept {
  const double* v = A_->valuePtr();
  const int nnz = static_cast<int>(A_->nonZeros());
  for (int k = 0; k < nnz; ++k) row_val_[csc_to_csr_[k]] = v[k];
  for (std::size_t e = 0; e < pair_prod_.size(); ++e)
    pair_prod_[e] = row_val_[pair_p_[e]] * row_val_[pair_q_[e]];
  const ConeLayout& L = *layout_;
  const int ld = static_cast<int>(B_.rows());
  for (int k = 0; k < L.num_soc; ++k) {
    const int r0 = L.soc_row[k], sb = soc_supp_ptr_[k], ns = soc_supp_ptr_[k + 1] - sb;
    for (int t = 0; t < ns; ++t) col_slot_[soc_supp_[sb + t]] = t;
    double* Ak = soc_A_dense_.data() + soc_A_off_[k];
    std::fill(Ak, Ak + ld * ns, 0.0);
    for (int r = 0; r < L.soc_dim[k]; ++r)
      for (int p = row_ptr_[r0 + r]; p < row_ptr_[r0 + r + 1]; ++p)
        Ak[col_slot_[col_idx_[p]] * ld + r] = row_val_[p];
    for (int t = 0; t < ns; ++t) col_slot_[soc_supp_[sb + t]] = -1;
  }
  // P (upper CSC) into the lower triangle: M's starting value in every factor().
  P_image_.setZero();
  p_max_diag_ = 0.0;
  for (int j = 0; j < n_; ++j) {
    for (int k = P_->outerIndexPtr()[j]; k < P_->outerIndexPtr()[j + 1]; ++k) {
      const int i = P_->innerIndexPtr()[k];
      P_image_(j, i) += P_->valuePtr()[k];  // (row j, col i), j ≥ i
      if (i == j) p_max_diag_ = std::max(p_max_diag_, std::abs(P_->valuePtr()[k]));
    }
  }
  factored_ = false;
  return KktStatus::Ok;
}

KktStatus DenseKkt::update_scaling(const ConeScaling& scaling) noexcept {
  // Over the contiguous nonnegative ranges, the validity test as one reduction (the loops
  // vectorise): every h must be positive and finite (+∞ fails h < ∞, NaN both comparisons).
  {
    const double* __restrict hs = scaling.h_nonneg.data();
    double* __restrict h = h_.data();
    double* __restrict hinv = hinv_.data();
    bool ok = true;
    for (std::size_t b = 0; b + 1 < nn_ranges_.size(); b += 2)
      for (int i = nn_ranges_[b]; i < nn_ranges_[b + 1]; ++i) {
        ok &= hs[i] > 0.0 && hs[i] < std::numeric_limits<double>::infinity();
        h[i] = hs[i];
        hinv[i] = 1.0 / hs[i];
      }
    if (!ok) return KktStatus::FactorError;
  }
  std::copy(scaling.eta2.begin(), scaling.eta2.end(), eta2_.begin());
  for (std::size_t k = 0; k < eta2_.size(); ++k) {
    if (!(eta2_[k] > 0.0) || !std::isfinite(eta2_[k])) return KktStatus::FactorError;
    eta_[k] = std::sqrt(eta2_[k]);
    inv_eta_[k] = 1.0 / eta_[k];
  }
  std::copy(scaling.soc_w.begin(), scaling.soc_w.end(), w_.begin());
  for (int k = 0; k < layout_->num_soc; ++k)
    inv_1pw0_[k] = 1.0 / (1.0 + w_[layout_->soc_w_offset[k]]);
  std::copy(scaling.soc_H.begin(), scaling.soc_H.end(), soc_H_.begin());
  factored_ = false;
  return KktStatus::Ok;
}

[[gnu::always_inline]] inline void DenseKkt::soc_hinv(int k, const double* v,
                                                      double* out) const noexcept {
  // H⁻¹ v = W⁻¹(W⁻¹ v): two well-conditioned products instead of η⁻²(2ŵŵᵀ − J) v, which
  // cancels catastrophically near the cone boundary. Both products in one pass; the
  // intermediate u = η W⁻¹ v is never stored.
  const int d = layout_->soc_dim[k];
  const double* __restrict w = w_.data() + layout_->soc_w_offset[k];
  const double* __restrict x = v;
  double* __restrict o = out;
  const double c = inv_1pw0_[k], ie2 = inv_eta_[k] * inv_eta_[k];
  dispatch_soc_dim(d, [&](auto D) {
    const int dd = soc_dim(D, d);
    // u = η W⁻¹ v: u₀ = w₀v₀ − w₁ᵀv₁, u₁ = v₁ + (w₁ᵀv₁ c − v₀) w₁.
    double w1v = 0.0;
    for (int i = 1; i < dd; ++i) w1v += w[i] * x[i];
    const double coef_v = w1v * c - x[0];
    const double u0 = w[0] * x[0] - w1v;
    // w₁ᵀu₁ = w₁ᵀv₁ + coef_v ‖w₁‖², ‖w₁‖² = w₀² − 1.
    const double w1u = w1v + coef_v * (w[0] * w[0] - 1.0);
    const double coef_u = w1u * c - u0;
    o[0] = ie2 * (w[0] * u0 - w1u);
    for (int i = 1; i < dd; ++i) o[i] = ie2 * (x[i] + (coef_v + coef_u) * w[i]);
  });
}

[[gnu::always_inline]] inline void DenseKkt::apply_hinv(const double* v,
                                                        double* out) const noexcept {
  const ConeLayout& L = *layout_;
  const double* __restrict x = v;
  double* __restrict o = out;
  const double* __restrict hinv = hinv_.data();
  for (std::size_t b = 0; b + 1 < nn_ranges_.size(); b += 2)
    for (int i = nn_ranges_[b]; i < nn_ranges_[b + 1]; ++i) o[i] = hinv[i] * x[i];
  for (int k = 0; k < L.num_soc; ++k) soc_hinv(k, x + L.soc_row[k], o + L.soc_row[k]);
}

[[gnu::always_inline]] inline void DenseKkt::apply_hinv2(const double* v1, const double* v2,
                                                         double* out1,
                                                         double* out2) const noexcept {
  const ConeLayout& L = *layout_;
  const double* __restrict x1 = v1;
  const double* __restrict x2 = v2;
  double* __restrict o1 = out1;
  double* __restrict o2 = out2;
  const double* __restrict hinv = hinv_.data();
  for (std::size_t b = 0; b + 1 < nn_ranges_.size(); b += 2)
    for (int i = nn_ranges_[b]; i < nn_ranges_[b + 1]; ++i) {
      o1[i] = hinv[i] * x1[i];
      o2[i] = hinv[i] * x2[i];
    }
  for (int k = 0; k < L.num_soc; ++k) {
    soc_hinv(k, x1 + L.soc_row[k], o1 + L.soc_row[k]);
    soc_hinv(k, x2 + L.soc_row[k], o2 + L.soc_row[k]);
  }
}

// ε = static_regularization_constant + static_regularization_proportional · max|diag K₀|.
double DenseKkt::static_epsilon() const noexcept {
  if (!settings_.static_regularization) return 0.0;
  const ConeLayout& L = *layout_;
  double max_diag = p_max_diag_;
  for (int i : nn_rows_) max_diag = std::max(max_diag, h_[i]);
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k];
    const double* Hk = soc_H_.data() + L.soc_dense_offset[k];
    for (int i = 0; i < d; ++i) max_diag = std::max(max_diag, std::abs(Hk[i * d + i]));
  }
  return settings_.static_regularization_constant +
         settings_.static_regularization_proportional * max_diag;
}

KktStatus DenseKkt::factor() noexcept {
  factored_ = false;
  full_ready_ = false;
  reduced_ok_ = true;
  const ConeLayout& L = *layout_;
  double* M = M_.data();
  const int N = N_;
  // M starts as P's lower triangle (update_values()).
  std::copy(P_image_.data(), P_image_.data() + N * N, M);

  // ε is needed here only on zero-cone rows; factor_full() takes its own.
  const double eps = neq_ > 0 ? static_epsilon() : 0.0;

  // Nonnegative rows: Σ h⁻¹ a aᵀ, one register sum per lower-triangle entry (setup()).
  {
    const int* __restrict gp = pair_group_ptr_.data();
    const int* __restrict tg = pair_target_.data();
    const int* __restrict pr = pair_row_.data();
    const double* __restrict pv = pair_prod_.data();
    const double* __restrict hinv = hinv_.data();
    const int groups = static_cast<int>(pair_target_.size());
    const int singles = pair_singles_;
    // The general loop's sum 0 + a is a exactly.
    for (int g = 0; g < singles; ++g) M[tg[g]] += hinv[pr[g]] * pv[g];
    for (int g = singles, e = gp[singles]; g < groups; ++g) {
      double acc = 0.0;
      for (const int end = gp[g + 1]; e < end; ++e) acc += hinv[pr[e]] * pv[e];
      M[tg[g]] += acc;
    }
  }

  // SOC blocks: BᵀB with B = W⁻¹ A_k on the block's column support.
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k];
    const int sb = soc_supp_ptr_[k], ns = soc_supp_ptr_[k + 1] - sb;
    // B = W⁻¹ A_k column by column from the dense A_k of update_values():
    // W⁻¹ = η⁻¹ [ŵ₀ ŵ₁ᵀ; ŵ₁ I + ŵ₁ŵ₁ᵀ/(1+ŵ₀)], ŵ = Jw̄.
    const double* Ak = soc_A_dense_.data() + soc_A_off_[k];
    const double* w = w_.data() + L.soc_w_offset[k];
    const double inv_eta = inv_eta_[k];
    const double w0 = w[0];
    const int ld = static_cast<int>(B_.rows());
    dispatch_soc_dim(d, [&](auto D) {
      const int dd = soc_dim(D, d);
      for (int t = 0; t < ns; ++t) {
        const double* a = Ak + t * ld;
        double* b = B_.data() + t * ld;
        double w1a = 0.0;  // ŵ₁ᵀ a₁ = −w̄₁ᵀ a₁
        for (int i = 1; i < dd; ++i) w1a -= w[i] * a[i];
        const double a0 = a[0];
        const double coef = a0 + w1a * inv_1pw0_[k];
        b[0] = inv_eta * (w0 * a0 + w1a);
        for (int i = 1; i < dd; ++i) b[i] = inv_eta * (a[i] - w[i] * coef);
      }
      for (int t1 = 0; t1 < ns; ++t1) {
        const double* b1 = B_.data() + t1 * ld;
        double* col = M + soc_supp_[sb + t1] * N;
        for (int t2 = t1; t2 < ns; ++t2) {
          const double* b2 = B_.data() + t2 * ld;
          double acc = 0.0;
          for (int i = 0; i < dd; ++i) acc += b1[i] * b2[i];
          col[soc_supp_[sb + t2]] += acc;
        }
      }
    });
  }

  // Zero-cone rows: A_eq below the x block (K₀ has 0 on their diagonal).
  for (int e = 0; e < neq_; ++e) {
    const int r = eq_rows_[e];
    for (int p = row_ptr_[r]; p < row_ptr_[r + 1]; ++p) M[col_idx_[p] * N + n_ + e] = row_val_[p];
  }

  // Static regularisation −ε on the equality block only: the x block P + Σ A_kᵀH_k⁻¹A_k is
  // positive semidefinite by construction, and a (near-)singular pivot there is replaced by
  // dynamic regularisation. Without ε on the x block the factor is usually of M₀ itself and a
  // solve needs no perturbation-removal step (10,000 control steps: same iterations, all
  // solved, given refinement that continues while it halves the residual).
  for (int e = 0; e < neq_; ++e) M[(n_ + e) * N + n_ + e] = -eps;

  LdlParams lp{n_, settings_.dynamic_regularization, settings_.dynamic_regularization_eps,
               settings_.dynamic_regularization_delta};
  if (!factor_fn_(N, M, D_.data(), Dinv_.data(), Lt_.data(), tmp_col_.data(), pert_.data(), lp)) {
    // The reduced matrix overflowed (H⁻¹ up to 1e16+ on active rows in the last iterations):
    // the full K̃ holds H itself, not its inverse, and stays finite.
    if (!factor_full()) return KktStatus::FactorError;
    reduced_ok_ = false;
    full_ready_ = true;
    factored_ = true;
    return KktStatus::Ok;
  }
  // The factor is exactly that of M₀ + diag(pert): static −ε plus the pivot replacements.
  for (int e = 0; e < neq_; ++e) pert_[n_ + e] -= eps;
  // Estimated relative error of a reduced solve (perturbation removed): rounding ≈ u·κ with the
  // pivot spread max|D|/min|D| standing in for κ (a lower bound of it, so this is a heuristic,
  // not a guarantee), plus the second-order error of removing the perturbation,
  // (‖pert‖/min|D|)². Below kSkipRefine the K₀ residual check is skipped: such factors occur in
  // the early, well-conditioned iterations, where the IPM does not need 1e-13 directions.
  double dmax = 0.0, dmin = std::numeric_limits<double>::infinity(), pmax = 0.0;
  for (int j = 0; j < N; ++j) {
    const double a = std::abs(D_[j]);
    dmax = std::max(dmax, a);
    dmin = std::min(dmin, a);
    pmax = std::max(pmax, std::abs(pert_[j]));
  }
  const double rel = pmax / dmin;
  // The perturbation-removal solve changes the answer by about rel (relative): skip it when that
  // is below the refinement tolerance.
  has_pert_ = rel > settings_.iterative_refinement_reltol;
  est_rel_error_ = std::numeric_limits<double>::epsilon() * (dmax / dmin) + rel * rel;
  skip_refine_ = est_rel_error_ < kSkipRefine;
  factored_ = true;
  return KktStatus::Ok;
}

void DenseKkt::reduce_rhs(const double* rx, const double* rz, double* y) noexcept {
  // t = H⁻¹ r_z on the eliminated rows (t_eq_ stays 0 on equality rows since setup);
  // y_x = r_x + Aᵀ t column by column.
  double* t = t_eq_.data();
  apply_hinv(rz, t);
  csc_cols_.gather(
      A_->innerIndexPtr(), A_->valuePtr(), t, y, [&](int j) { return rx[j]; },
      [](double acc, double prod) { return acc + prod; });
  for (int e = 0; e < neq_; ++e) y[n_ + e] = rz[eq_rows_[e]];
}

void DenseKkt::factor_solve(double* v) const noexcept {
  solve_fn_(N_, M_.data(), Lt_.data(), Dinv_.data(), v);
}

void DenseKkt::recover(const double* v, const double* rz, double* dx, double* dz) noexcept {
  double* __restrict t = tmp_m_.data();
  double* __restrict ox = dx;
  double* __restrict oz = dz;
  for (int j = 0; j < n_; ++j) ox[j] = v[j];
  for (int e = 0; e < neq_; ++e) oz[eq_rows_[e]] = v[n_ + e];
  // t = A dx − r_z row by row (CSR gather: the sum stays in a register), then
  // dz = H⁻¹ t on the eliminated rows. residual() reuses t for the z rows.
  csr_rows_.gather(
      col_idx_.data(), row_val_.data(), ox, t, [&](int i) { return -rz[i]; },
      [](double acc, double prod) { return acc + prod; });
  apply_hinv(t, oz);
}

void DenseKkt::reduced_solve(const double* rx, const double* rz, double* dx, double* dz,
                             bool remove_perturbation) noexcept {
  double* y = y_.data();
  reduce_rhs(rx, rz, y);
  factor_solve(y);
  if (remove_perturbation && has_pert_) {
    // One refinement step of the reduced system against M₀: its residual at y is exactly
    // diag(pert)·y (the factor is of M₀ + diag(pert)), so it costs one triangular solve pair.
    double* c = red_cor_.data();
    for (int j = 0; j < N_; ++j) c[j] = pert_[j] * y[j];
    factor_solve(c);
    for (int j = 0; j < N_; ++j) y[j] += c[j];
  }
  recover(y, rz, dx, dz);
}

void DenseKkt::reduced_solve2(const double* rx1, const double* rz1, double* dx1, double* dz1,
                              const double* rx2, const double* rz2, double* dx2,
                              double* dz2) noexcept {
  double* y1 = y_.data();
  double* y2 = y2_.data();
  {
    // reduce_rhs for both.
    double* t1 = t_eq_.data();
    double* t2 = t_eq2_.data();
    apply_hinv2(rz1, rz2, t1, t2);
    csc_cols_.gather2(
        A_->innerIndexPtr(), A_->valuePtr(), t1, t2, y1, y2, [&](int j) { return rx1[j]; },
        [&](int j) { return rx2[j]; }, [](double acc, double prod) { return acc + prod; });
    for (int e = 0; e < neq_; ++e) {
      y1[n_ + e] = rz1[eq_rows_[e]];
      y2[n_ + e] = rz2[eq_rows_[e]];
    }
  }
  solve2_fn_(N_, M_.data(), Lt_.data(), Dinv_.data(), y1, y2);
  if (has_pert_) {
    // As in reduced_solve, for each right-hand side.
    for (double* y : {y1, y2}) {
      double* c = red_cor_.data();
      for (int j = 0; j < N_; ++j) c[j] = pert_[j] * y[j];
      factor_solve(c);
      for (int j = 0; j < N_; ++j) y[j] += c[j];
    }
  }
  {
    // recover for both; tmp_m_ and tmp_m2_ keep A dx − r_z for the residuals.
    for (int j = 0; j < n_; ++j) {
      dx1[j] = y1[j];
      dx2[j] = y2[j];
    }
    for (int e = 0; e < neq_; ++e) {
      dz1[eq_rows_[e]] = y1[n_ + e];
      dz2[eq_rows_[e]] = y2[n_ + e];
    }
    double* __restrict t1 = tmp_m_.data();
    double* __restrict t2 = tmp_m2_.data();
    csr_rows_.gather2(
        col_idx_.data(), row_val_.data(), dx1, dx2, t1, t2, [&](int i) { return -rz1[i]; },
        [&](int i) { return -rz2[i]; }, [](double acc, double prod) { return acc + prod; });
    apply_hinv2(t1, t2, dz1, dz2);
  }
}

double DenseKkt::residual(const double* rhs_x, const double* rhs_z, const double* sx,
                          const double* sz, double* res_x, double* res_z,
                          const double* ax_minus_rhs) const noexcept {
  const ConeLayout& L = *layout_;
  // res_x = rhs_x − P sx (symmetric from the upper triangle) − Aᵀ sz; res_z = rhs_z − A sx + H sz.
  double* __restrict rx = res_x;
  double* __restrict rz = res_z;
  const double* __restrict x = sx;
  const double* __restrict z = sz;
  const int* __restrict Pp = P_->outerIndexPtr();
  const int* __restrict Pi = P_->innerIndexPtr();
  const double* __restrict Pv = P_->valuePtr();
  // Aᵀ sz by columns (gather).
  csc_cols_.gather(
      A_->innerIndexPtr(), A_->valuePtr(), z, rx, [&](int j) { return rhs_x[j]; },
      [](double acc, double prod) { return acc - prod; });
  if (p_diagonal_) {
    // The general loop's rx_j −= 0 + P_jj x_j, without its per-column branch.
    for (int k = 0; k < Pp[n_]; ++k) rx[Pi[k]] -= 0.0 + Pv[k] * x[Pi[k]];
  }
  for (int j = 0, k = 0; j < n_ && !p_diagonal_; ++j) {
    double acc = 0.0;
    const double xj = x[j];
    for (const int e = Pp[j + 1]; k < e; ++k) {
      const int i = Pi[k];
      if (i != j) {
        rx[i] -= Pv[k] * xj;
        acc += Pv[k] * x[i];
      } else {
        acc += Pv[k] * xj;
      }
    }
    rx[j] -= acc;
  }
  if (ax_minus_rhs) {
    // ax_minus_rhs = A sx − rhs_z from recover(): the z rows need no pass over A.
    for (int i = 0; i < m_; ++i) rz[i] = -ax_minus_rhs[i];
  } else {
    csr_rows_.gather(
        col_idx_.data(), row_val_.data(), x, rz, [&](int i) { return rhs_z[i]; },
        [](double acc, double prod) { return acc - prod; });
  }
  // res_z += H sz (K₀'s (2,2) block is −H), blockwise over contiguous nonnegative ranges.
  const double* __restrict h = h_.data();
  for (std::size_t b = 0; b + 1 < nn_ranges_.size(); b += 2)
    for (int i = nn_ranges_[b]; i < nn_ranges_[b + 1]; ++i) rz[i] += h[i] * z[i];
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k], r0 = L.soc_row[k];
    const double* w = w_.data() + L.soc_w_offset[k];
    double* t = tmp_m_.data() + r0;
    dispatch_soc_dim(d, [&](auto D) {
      const int dd = soc_dim(D, d);
      soc_mul_H(w, eta_[k], inv_1pw0_[k], dd, z + r0, t);
      for (int r = 0; r < dd; ++r) rz[r0 + r] += t[r];
    });
  }
  const double nx = inf_norm(rx, n_), nz = inf_norm(rz, m_);
  return std::isnan(nx) || std::isnan(nz) ? std::numeric_limits<double>::quiet_NaN()
                                          : std::max(nx, nz);
}

// K̃ = [P + εI, Aᵀ; A, −(H + εI)] in full, LU-factored in place with partial (row) pivoting.
// Column-major right-looking elimination; piv_[k] is the row swapped into position k.
bool DenseKkt::factor_full() noexcept {
  const ConeLayout& L = *layout_;
  const int N = n_ + m_;
  eps_ = static_epsilon();
  double* K = K_.data();
  K_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int k = P_->outerIndexPtr()[j]; k < P_->outerIndexPtr()[j + 1]; ++k) {
      const int i = P_->innerIndexPtr()[k];
      K[j * N + i] += P_->valuePtr()[k];
      if (i != j) K[i * N + j] += P_->valuePtr()[k];
    }
    K[j * N + j] += eps_;
    for (int k = A_->outerIndexPtr()[j]; k < A_->outerIndexPtr()[j + 1]; ++k) {
      const int r = n_ + A_->innerIndexPtr()[k];
      K[j * N + r] = A_->valuePtr()[k];  // A below the x block
      K[r * N + j] = A_->valuePtr()[k];  // Aᵀ right of it
    }
  }
  for (int i = 0; i < m_; ++i) K[(n_ + i) * N + n_ + i] = -eps_;  // zero rows: H = 0
  for (int i : nn_rows_) K[(n_ + i) * N + n_ + i] -= h_[i];
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k], r0 = n_ + L.soc_row[k];
    const double* Hk = soc_H_.data() + L.soc_dense_offset[k];
    for (int c = 0; c < d; ++c)
      for (int r = 0; r < d; ++r) K[(r0 + c) * N + r0 + r] -= Hk[c * d + r];
  }
  for (int k = 0; k < N; ++k) {
    double* ck = K + k * N;
    int p = k;
    double best = std::abs(ck[k]);
    for (int i = k + 1; i < N; ++i)
      if (std::abs(ck[i]) > best) {
        best = std::abs(ck[i]);
        p = i;
      }
    if (!(best > 0.0) || !std::isfinite(best)) return false;
    piv_[k] = p;
    if (p != k)
      for (int j = 0; j < N; ++j) std::swap(K[j * N + k], K[j * N + p]);
    const double inv = 1.0 / ck[k];
    for (int i = k + 1; i < N; ++i) ck[i] *= inv;
    for (int j = k + 1; j < N; ++j) {
      double* cj = K + j * N;
      const double f = cj[k];
      if (f == 0.0) continue;
      for (int i = k + 1; i < N; ++i) cj[i] -= ck[i] * f;
    }
  }
  return true;
}

void DenseKkt::full_solve(const double* rx, const double* rz, double* dx, double* dz) noexcept {
  const int N = n_ + m_;
  const double* K = K_.data();
  double* v = full_v_.data();
  for (int j = 0; j < n_; ++j) v[j] = rx[j];
  for (int i = 0; i < m_; ++i) v[n_ + i] = rz[i];
  for (int k = 0; k < N; ++k)
    if (piv_[k] != k) std::swap(v[k], v[piv_[k]]);
  for (int k = 0; k < N; ++k) {
    const double vk = v[k];
    if (vk == 0.0) continue;
    const double* ck = K + k * N;
    for (int i = k + 1; i < N; ++i) v[i] -= ck[i] * vk;
  }
  for (int k = N - 1; k >= 0; --k) {
    const double* ck = K + k * N;
    v[k] /= ck[k];
    const double vk = v[k];
    for (int i = 0; i < k; ++i) v[i] -= ck[i] * vk;
  }
  for (int j = 0; j < n_; ++j) dx[j] = v[j];
  for (int i = 0; i < m_; ++i) dz[i] = v[n_ + i];
}

double DenseKkt::refine(const double* rhs_x, const double* rhs_z, double* sx, double* sz,
                        double norm, double tol, bool full) noexcept {
  for (int it = 0; it < settings_.iterative_refinement_max_iter && norm > tol; ++it) {
    if (full) {
      full_solve(res_x_.data(), res_z_.data(), cor_x_.data(), cor_z_.data());
    } else {
      reduced_solve(res_x_.data(), res_z_.data(), cor_x_.data(), cor_z_.data(), false);
    }
    for (int j = 0; j < n_; ++j) try_x_[j] = sx[j] + cor_x_[j];
    for (int i = 0; i < m_; ++i) try_z_[i] = sz[i] + cor_z_[i];
    const double new_norm = residual(rhs_x, rhs_z, try_x_.data(), try_z_.data(), try_rx_.data(),
                                     try_rz_.data(), nullptr);
    if (!(new_norm < norm)) break;  // no improvement: keep the previous solution
    for (int j = 0; j < n_; ++j) sx[j] = try_x_[j];
    for (int i = 0; i < m_; ++i) sz[i] = try_z_[i];
    res_x_.swap(try_rx_);
    res_z_.swap(try_rz_);
    const double ratio = norm / new_norm;
    norm = new_norm;
    if (ratio < std::min(settings_.iterative_refinement_stop_ratio, kDenseStopRatio)) break;
  }
  return norm;
}

KktStatus DenseKkt::solve(std::span<const double> rhs_x, std::span<const double> rhs_z,
                          std::span<double> dx, std::span<double> dz) noexcept {
  if (!factored_) return KktStatus::SolveError;
  double* sx = dx.data();
  double* sz = dz.data();
  if (!settings_.iterative_refinement) {
    if (!reduced_ok_) {
      full_solve(rhs_x.data(), rhs_z.data(), sx, sz);
    } else {
      reduced_solve(rhs_x.data(), rhs_z.data(), sx, sz, false);
    }
    return finite_or_error(sx, sz);
  }
  if (!reduced_ok_) {
    const double rhs_norm = std::max(inf_norm(rhs_x.data(), n_), inf_norm(rhs_z.data(), m_));
    return refined_full_solve(rhs_x.data(), rhs_z.data(), sx, sz,
                              refinement_tolerance(settings_, rhs_norm), kNoReducedAnswer);
  }
  reduced_solve(rhs_x.data(), rhs_z.data(), sx, sz, true);
  return refine_reduced_answer(rhs_x.data(), rhs_z.data(), sx, sz, tmp_m_.data());
}

KktStatus DenseKkt::solve2(std::span<const double> rhs1_x, std::span<const double> rhs1_z,
                           std::span<double> dx1, std::span<double> dz1,
                           std::span<const double> rhs2_x, std::span<const double> rhs2_z,
                           std::span<double> dx2, std::span<double> dz2) noexcept {
  if (!factored_ || !settings_.iterative_refinement || !reduced_ok_)
    return KktSolver::solve2(rhs1_x, rhs1_z, dx1, dz1, rhs2_x, rhs2_z, dx2, dz2);
  reduced_solve2(rhs1_x.data(), rhs1_z.data(), dx1.data(), dz1.data(), rhs2_x.data(), rhs2_z.data(),
                 dx2.data(), dz2.data());
  // The first answer is finished before the second (as two solve() calls would): its
  // refinement reuses tmp_m_, the second's A dx − r_z is in tmp_m2_.
  const KktStatus st1 = with_first_floor([&] {
    return refine_reduced_answer(rhs1_x.data(), rhs1_z.data(), dx1.data(), dz1.data(),
                                 tmp_m_.data());
  });
  if (st1 != KktStatus::Ok) return st1;
  return refine_reduced_answer(rhs2_x.data(), rhs2_z.data(), dx2.data(), dz2.data(),
                               tmp_m2_.data());
}

KktStatus DenseKkt::refine_reduced_answer(const double* rhs_x, const double* rhs_z, double* sx,
                                          double* sz, const double* ax_minus_rhs) noexcept {
  if (skip_refine_) return finite_or_error(sx, sz);
  const double rhs_norm = std::max(inf_norm(rhs_x, n_), inf_norm(rhs_z, m_));
  const double tol = refinement_tolerance(settings_, rhs_norm);
  // The same heuristic as skip_refine_, against this solve's tolerance: with the IPM's floor
  // (inexact Newton, kkt.hpp) most solves of the early iterations need no K₀ residual.
  if (est_rel_error_ * rhs_norm <= tol) return finite_or_error(sx, sz);
  const double norm = residual(rhs_x, rhs_z, sx, sz, res_x_.data(), res_z_.data(), ax_minus_rhs);
  const double reduced_norm = refine(rhs_x, rhs_z, sx, sz, norm, tol, false);
  if (reduced_norm <= std::max(tol, kFullFallbackResidual * (1.0 + rhs_norm)))
    return finite_or_error(sx, sz);
  // The reduced factor is far too inaccurate for this scaling: try the full K̃ (built once per
  // factor()) and keep whichever answer has the smaller K₀ residual.
  if (!full_ready_) full_ready_ = factor_full();
  if (!full_ready_) return finite_or_error(sx, sz);
  for (int j = 0; j < n_; ++j) alt_x_[j] = sx[j];
  for (int i = 0; i < m_; ++i) alt_z_[i] = sz[i];
  return refined_full_solve(rhs_x, rhs_z, sx, sz, tol, reduced_norm);
}

KktStatus DenseKkt::refined_full_solve(const double* rhs_x, const double* rhs_z, double* sx,
                                       double* sz, double tol, double reduced_norm) noexcept {
  full_solve(rhs_x, rhs_z, sx, sz);
  double norm = residual(rhs_x, rhs_z, sx, sz, res_x_.data(), res_z_.data(), nullptr);
  norm = refine(rhs_x, rhs_z, sx, sz, norm, tol, true);
  // A non-finite residual loses; alt_x_/alt_z_ hold the reduced answer when there is one.
  if (std::isfinite(reduced_norm) && !(norm < reduced_norm)) {
    for (int j = 0; j < n_; ++j) sx[j] = alt_x_[j];
    for (int i = 0; i < m_; ++i) sz[i] = alt_z_[i];
  }
  return finite_or_error(sx, sz);
}

KktStatus DenseKkt::finite_or_error(const double* sx, const double* sz) const noexcept {
  return all_finite(sx, n_) && all_finite(sz, m_) ? KktStatus::Ok : KktStatus::SolveError;
}

}  // namespace hoclbf::conic::detail
