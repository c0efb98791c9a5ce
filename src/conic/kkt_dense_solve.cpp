// Dense KKT backend (kkt_dense.hpp): the solves — reduction of the right-hand side, the
// triangular solves, recovery of the eliminated rows, and refinement against K₀ with the switch
// to the full-K̃ fallback (kkt_dense_full.cpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "cones.hpp"
#include "kkt_dense.hpp"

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
// chain of dependent additions is latency-bound (three calls per IPM iteration).
bool all_finite(const double* __restrict v, int len) noexcept {
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  int i = 0;
  for (; i + 4 <= len; i += 4)
    for (int l = 0; l < 4; ++l) acc[l] += 0.0 * v[i + l];
  for (; i < len; ++i) acc[0] += 0.0 * v[i];
  return (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0;
}

// A reduced answer whose K₀ residual is below this (relative to 1 + ‖rhs‖∞) is kept even when
// refinement stopped short of its tolerance: the IPM absorbs such errors, and switching factors
// for some solves of an iteration but not others perturbs the path. Without ε on the x block
// (factor()) the constant solve [−q; b] of the last iterations refines only to about 1e-7, so
// the switch point must lie below that to catch it; much tighter (1e-9) and the switching itself
// stalls solves, while never switching stalls LPs whose reduced matrix is too ill-conditioned.
constexpr double kFullFallbackResidual = 1e-8;

// The dense backend keeps refining while a step at least halves the K₀ residual, even when
// Settings asks to stop earlier (default 5): without ε on the reduced x block, the constant
// solve [−q; b] of the last iterations converges slowly, by less than a factor 5 per step, and
// stopping there leaves it short of its tolerance. (The sparse backend keeps the setting: its x
// block carries ε, and this override is for the dense backend's unregularised one.)
constexpr double kDenseStopRatio = 2.0;

// refined_full_solve's reduced_norm when there is no reduced answer to compare with.
constexpr double kNoReducedAnswer = std::numeric_limits<double>::infinity();

}  // namespace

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

double DenseKkt::soc_rows_residual(const double* sz, const double* rhs_z,
                                   const double* ax_minus_rhs, double& rhs_max) noexcept {
  // K₀'s z rows are rhs_z − A dx + H dz = H dz − ax_minus_rhs; try_rz_ is free until refine().
  const ConeLayout& L = *layout_;
  double r = 0.0, b = 0.0;
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k], r0 = L.soc_row[k];
    const double* w = w_.data() + L.soc_w_offset[k];
    double* t = try_rz_.data() + r0;
    dispatch_soc_dim(d, [&](auto D) {
      const int dd = soc_dim(D, d);
      soc_mul_H(w, eta_[k], inv_1pw0_[k], dd, sz + r0, t);
      for (int i = 0; i < dd; ++i) {
        r = std::max(r, std::abs(t[i] - ax_minus_rhs[r0 + i]));
        b = std::max(b, std::abs(rhs_z[r0 + i]));
      }
    });
  }
  rhs_max = b;
  return r;
}

KktStatus DenseKkt::refine_reduced_answer(const double* rhs_x, const double* rhs_z, double* sx,
                                          double* sz, const double* ax_minus_rhs) noexcept {
  // The a-priori estimate covers the reduced factor, not the recovery: dz = H⁻¹(A dx − r_z) on a
  // second-order cone near its boundary is known only to u·‖dz‖, and H·dz then misses A dx − r_z
  // by up to u·λ_max(H)·‖dz‖ — K₀ residuals of 1e-9 … 1e-5 on 1- and 2-variable programs whose
  // M is perfectly conditioned. So a skip also needs those rows' residual (a product with each
  // H_k) within the bound; for skip_refine_ a lower bound than max(tol, kSkipRefine·‖rhs‖∞)
  // that needs no pass over the whole right-hand side.
  if (skip_refine_ && !check_soc_rows_) return finite_or_error(sx, sz);
  if (skip_refine_) {
    double rhs_soc = 0.0;
    const double r_soc = soc_rows_residual(sz, rhs_z, ax_minus_rhs, rhs_soc);
    const double bound =
        std::max({refinement_floor_, settings_.iterative_refinement_abstol, kSkipRefine * rhs_soc});
    if (!(r_soc > bound)) return finite_or_error(sx, sz);
  }
  const double rhs_norm = std::max(inf_norm(rhs_x, n_), inf_norm(rhs_z, m_));
  const double tol = refinement_tolerance(settings_, rhs_norm);
  // The same estimate against this solve's tolerance: with the IPM's floor (inexact Newton,
  // kkt.hpp) most solves of the early iterations need no K₀ residual.
  if (!skip_refine_ && est_rel_error_ * rhs_norm <= tol) {
    if (!check_soc_rows_) return finite_or_error(sx, sz);
    double rhs_soc = 0.0;
    if (!(soc_rows_residual(sz, rhs_z, ax_minus_rhs, rhs_soc) > tol))
      return finite_or_error(sx, sz);
  }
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
