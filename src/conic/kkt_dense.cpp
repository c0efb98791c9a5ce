// Dense KKT backend (kkt_dense.hpp): setup, values and scaling, and the factorisation of the
// reduced matrix.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "kkt_dense.hpp"
#include "soc_dim.hpp"

namespace hoclbf::conic::detail {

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
  const LdlKernels kernels = ldl_kernels(N_);
  factor_fn_ = kernels.factor;
  solve_fn_ = kernels.solve;
  solve2_fn_ = kernels.solve2;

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
  // (scattering row by row stalls on store-to-load forwarding: consecutive rows hit the same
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
    // are most of them in control programs, whose inequality rows rarely share a pair of columns.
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
  // padded leading dimension (≤ kFixedMaxLd for N ≤ kFixedMax): 2·kFixedMaxLd² entries.
  M_.setZero(N_ * N_ + 4);
  P_image_.setZero(N_, N_);
  Lt_.setZero(std::max(N_ * N_, 2 * kFixedMaxLd * kFixedMaxLd));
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
  // κ(H_k) = ((w̄₀ + ‖w̄₁‖)/(w̄₀ − ‖w̄₁‖))² = (w̄₀ + ‖w̄₁‖)⁴ (w̄ᵀJw̄ = 1) bounds the relative error
  // of H_k(H_k⁻¹v) by u·κ: below a tenth of the skip threshold (the tolerance is at least
  // 1e-13·‖rhs‖∞) a skipped K₀ check needs no look at the SOC rows (refine_reduced_answer).
  double kappa = 1.0;
  for (int k = 0; k < layout_->num_soc; ++k) {
    const double w0 = w_[layout_->soc_w_offset[k]];
    inv_1pw0_[k] = 1.0 / (1.0 + w0);
    const double r = w0 + std::sqrt(std::max(0.0, w0 * w0 - 1.0));
    kappa = std::max(kappa, (r * r) * (r * r));
  }
  check_soc_rows_ = std::numeric_limits<double>::epsilon() * kappa > 0.1 * kSkipRefine;
  std::copy(scaling.soc_H.begin(), scaling.soc_H.end(), soc_H_.begin());
  factored_ = false;
  return KktStatus::Ok;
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
  // solve needs no perturbation-removal step; the slower convergence of the constant solve's
  // refinement that comes with it is why refinement continues while it halves the residual
  // (kDenseStopRatio, kkt_dense_solve.cpp).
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

}  // namespace hoclbf::conic::detail
