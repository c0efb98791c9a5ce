#include "kkt_dense.hpp"

#include "cones.hpp"

#include <algorithm>
#include <cmath>

namespace hoclbf::conic::detail {

namespace {
double inf_norm(const double* v, int len) noexcept {
  double r = 0.0;
  for (int i = 0; i < len; ++i) r = std::max(r, std::abs(v[i]));
  return r;
}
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
  neq_ = static_cast<int>(eq_rows_.size());
  N_ = n_ + neq_;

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
  soc_tmp_.assign(std::max(max_dim, 1), 0.0);

  h_.assign(m_, 1.0);
  hinv_.assign(m_, 1.0);
  eta2_.assign(layout.num_soc, 1.0);
  eta_.assign(layout.num_soc, 1.0);
  inv_eta_.assign(layout.num_soc, 1.0);
  w_.assign(layout.soc_w_size, 0.0);
  soc_H_.assign(layout.soc_dense_size, 0.0);

  M_.setZero(N_, N_);
  D_.setZero(N_);
  Dinv_.setZero(N_);
  y_.setZero(N_);
  tmp_col_.setZero(N_);
  tmp_m_.setZero(m_);
  res_x_.setZero(n_);
  res_z_.setZero(m_);
  cor_x_.setZero(n_);
  cor_z_.setZero(m_);
  try_x_.setZero(n_);
  try_z_.setZero(m_);
  try_rx_.setZero(n_);
  try_rz_.setZero(m_);
  factored_ = false;
  return update_values();
}

KktStatus DenseKkt::update_values() noexcept {
  const double* v = A_->valuePtr();
  const int nnz = static_cast<int>(A_->nonZeros());
  for (int k = 0; k < nnz; ++k) row_val_[csc_to_csr_[k]] = v[k];
  factored_ = false;
  return KktStatus::Ok;
}

KktStatus DenseKkt::update_scaling(const ConeScaling& scaling) noexcept {
  for (int i : nn_rows_) {
    const double h = scaling.h_nonneg[i];
    if (!(h > 0.0) || !std::isfinite(h)) return KktStatus::FactorError;
    h_[i] = h;
    hinv_[i] = 1.0 / h;
  }
  std::copy(scaling.eta2.begin(), scaling.eta2.end(), eta2_.begin());
  for (std::size_t k = 0; k < eta2_.size(); ++k) {
    if (!(eta2_[k] > 0.0) || !std::isfinite(eta2_[k])) return KktStatus::FactorError;
    eta_[k] = std::sqrt(eta2_[k]);
    inv_eta_[k] = 1.0 / eta_[k];
  }
  std::copy(scaling.soc_w.begin(), scaling.soc_w.end(), w_.begin());
  std::copy(scaling.soc_H.begin(), scaling.soc_H.end(), soc_H_.begin());
  factored_ = false;
  return KktStatus::Ok;
}

void DenseKkt::soc_hinv(int k, const double* v, double* out) const noexcept {
  // H⁻¹ v = W⁻¹(W⁻¹ v): two well-conditioned products instead of η⁻²(2ŵŵᵀ − J) v, which
  // cancels catastrophically near the cone boundary.
  const int d = layout_->soc_dim[k];
  const double* w = w_.data() + layout_->soc_w_offset[k];
  soc_mul_Winv(w, inv_eta_[k], d, v, out);
  soc_mul_Winv(w, inv_eta_[k], d, out, out);
}

KktStatus DenseKkt::factor() noexcept {
  factored_ = false;
  const ConeLayout& L = *layout_;
  double* M = M_.data();
  const int N = N_;
  M_.setZero();

  // P (upper CSC) into the lower triangle.
  double max_diag = 0.0;
  for (int j = 0; j < n_; ++j) {
    for (int k = P_->outerIndexPtr()[j]; k < P_->outerIndexPtr()[j + 1]; ++k) {
      const int i = P_->innerIndexPtr()[k];
      M[i * N + j] += P_->valuePtr()[k];  // (row j, col i), j ≥ i
      if (i == j) max_diag = std::max(max_diag, std::abs(P_->valuePtr()[k]));
    }
  }
  for (int i : nn_rows_) max_diag = std::max(max_diag, h_[i]);
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k];
    const double* Hk = soc_H_.data() + L.soc_dense_offset[k];
    for (int i = 0; i < d; ++i) max_diag = std::max(max_diag, std::abs(Hk[i * d + i]));
  }
  const double eps = settings_.static_regularization
                         ? settings_.static_regularization_constant +
                               settings_.static_regularization_proportional * max_diag
                         : 0.0;
  for (int j = 0; j < n_; ++j) M[j * N + j] += eps;

  // Nonnegative rows: Σ h⁻¹ a aᵀ over each row's pattern (lower triangle: row ≥ col).
  for (int i : nn_rows_) {
    const double w = hinv_[i];
    const int b = row_ptr_[i], e = row_ptr_[i + 1];
    for (int p = b; p < e; ++p) {
      const int c = col_idx_[p];
      const double wa = w * row_val_[p];
      double* col = M + c * N;
      for (int q = p; q < e; ++q) col[col_idx_[q]] += wa * row_val_[q];
    }
  }

  // SOC blocks: BᵀB with B = W⁻¹ A_k on the block's column support.
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k], r0 = L.soc_row[k];
    const int sb = soc_supp_ptr_[k], ns = soc_supp_ptr_[k + 1] - sb;
    for (int t = 0; t < ns; ++t) col_slot_[soc_supp_[sb + t]] = t;
    // Dense A_k on the support, then B = W⁻¹ A_k row by row:
    // W⁻¹ = η⁻¹ [ŵ₀ ŵ₁ᵀ; ŵ₁ I + ŵ₁ŵ₁ᵀ/(1+ŵ₀)], ŵ = Jw̄.
    B_.topLeftCorner(d, ns).setZero();
    for (int r = 0; r < d; ++r)
      for (int p = row_ptr_[r0 + r]; p < row_ptr_[r0 + r + 1]; ++p)
        B_(r, col_slot_[col_idx_[p]]) = row_val_[p];
    const double* w = w_.data() + L.soc_w_offset[k];
    const double inv_eta = inv_eta_[k];
    const double w0 = w[0];
    for (int t = 0; t < ns; ++t) {
      double* a = B_.data() + t * B_.rows();
      double w1a = 0.0;  // ŵ₁ᵀ a₁ = −w̄₁ᵀ a₁
      for (int i = 1; i < d; ++i) w1a -= w[i] * a[i];
      const double a0 = a[0];
      const double coef = a0 + w1a / (1.0 + w0);
      a[0] = inv_eta * (w0 * a0 + w1a);
      for (int i = 1; i < d; ++i) a[i] = inv_eta * (a[i] - w[i] * coef);
    }
    for (int t1 = 0; t1 < ns; ++t1) {
      const double* b1 = B_.data() + t1 * B_.rows();
      double* col = M + soc_supp_[sb + t1] * N;
      for (int t2 = t1; t2 < ns; ++t2) {
        const double* b2 = B_.data() + t2 * B_.rows();
        double acc = 0.0;
        for (int i = 0; i < d; ++i) acc += b1[i] * b2[i];
        col[soc_supp_[sb + t2]] += acc;
      }
    }
    for (int t = 0; t < ns; ++t) col_slot_[soc_supp_[sb + t]] = -1;
  }

  // Zero-cone rows: A_eq below the x block, −ε on their diagonal.
  for (int e = 0; e < neq_; ++e) {
    const int r = eq_rows_[e];
    for (int p = row_ptr_[r]; p < row_ptr_[r + 1]; ++p) M[col_idx_[p] * N + n_ + e] = row_val_[p];
    M[(n_ + e) * N + n_ + e] = -eps;
  }

  // Unpivoted right-looking LDLᵀ on the lower triangle, column-major, with dynamic
  // regularisation: expected pivot sign + on the x block, − on the equality block.
  const bool dyn = settings_.dynamic_regularization;
  const double dyn_eps = settings_.dynamic_regularization_eps;
  const double dyn_delta = settings_.dynamic_regularization_delta;
  double* tmp = tmp_col_.data();
  for (int j = 0; j < N; ++j) {
    double* cj = M + j * N;
    double d = cj[j];
    const double sign = j < n_ ? 1.0 : -1.0;
    if (dyn && sign * d <= dyn_eps) d = sign * dyn_delta;
    if (!std::isfinite(d) || d == 0.0) return KktStatus::FactorError;
    D_[j] = d;
    const double inv = 1.0 / d;
    Dinv_[j] = inv;
    for (int i = j + 1; i < N; ++i) {
      tmp[i] = cj[i];
      cj[i] *= inv;
    }
    for (int k = j + 1; k < N; ++k) {
      const double f = tmp[k];
      if (f == 0.0) continue;
      double* ck = M + k * N;
      for (int i = k; i < N; ++i) ck[i] -= cj[i] * f;
    }
  }
  factored_ = true;
  return KktStatus::Ok;
}

void DenseKkt::reduced_solve(const double* rx, const double* rz, double* dx, double* dz) noexcept {
  const ConeLayout& L = *layout_;
  double* y = y_.data();
  double* t = tmp_m_.data();
  for (int j = 0; j < n_; ++j) y[j] = rx[j];
  // y_x += Aᵀ H⁻¹ r_z on the eliminated rows; t holds H⁻¹ r_z (0 on equality rows).
  for (int r : eq_rows_) t[r] = 0.0;
  for (int i : nn_rows_) t[i] = hinv_[i] * rz[i];
  for (int k = 0; k < L.num_soc; ++k) soc_hinv(k, rz + L.soc_row[k], t + L.soc_row[k]);
  for (int i = 0; i < m_; ++i) {
    const double ti = t[i];
    if (ti == 0.0) continue;
    for (int p = row_ptr_[i]; p < row_ptr_[i + 1]; ++p) y[col_idx_[p]] += row_val_[p] * ti;
  }
  for (int e = 0; e < neq_; ++e) y[n_ + e] = rz[eq_rows_[e]];

  const int N = N_;
  const double* M = M_.data();
  for (int j = 0; j < N; ++j) {
    const double yj = y[j];
    if (yj == 0.0) continue;
    const double* cj = M + j * N;
    for (int i = j + 1; i < N; ++i) y[i] -= cj[i] * yj;
  }
  for (int j = 0; j < N; ++j) y[j] *= Dinv_[j];
  for (int j = N - 1; j >= 0; --j) {
    const double* cj = M + j * N;
    double acc = y[j];
    for (int i = j + 1; i < N; ++i) acc -= cj[i] * y[i];
    y[j] = acc;
  }

  for (int j = 0; j < n_; ++j) dx[j] = y[j];
  for (int e = 0; e < neq_; ++e) dz[eq_rows_[e]] = y[n_ + e];
  // dz = H⁻¹ (A dx − r_z) on the eliminated rows.
  for (int i = 0; i < m_; ++i) {
    double acc = 0.0;
    for (int p = row_ptr_[i]; p < row_ptr_[i + 1]; ++p) acc += row_val_[p] * dx[col_idx_[p]];
    t[i] = acc - rz[i];
  }
  for (int i : nn_rows_) dz[i] = hinv_[i] * t[i];
  for (int k = 0; k < L.num_soc; ++k) soc_hinv(k, t + L.soc_row[k], dz + L.soc_row[k]);
}

double DenseKkt::residual(const double* rhs_x, const double* rhs_z, const double* sx,
                          const double* sz, double* res_x, double* res_z) const noexcept {
  const ConeLayout& L = *layout_;
  for (int j = 0; j < n_; ++j) res_x[j] = rhs_x[j];
  for (int i = 0; i < m_; ++i) res_z[i] = rhs_z[i];
  // res_x −= P sx (symmetric from the upper triangle) + Aᵀ sz.
  const int* Pp = P_->outerIndexPtr();
  const int* Pi = P_->innerIndexPtr();
  const double* Pv = P_->valuePtr();
  for (int j = 0; j < n_; ++j) {
    for (int k = Pp[j]; k < Pp[j + 1]; ++k) {
      const int i = Pi[k];
      res_x[i] -= Pv[k] * sx[j];
      if (i != j) res_x[j] -= Pv[k] * sx[i];
    }
  }
  const int* Ap = A_->outerIndexPtr();
  const int* Ai = A_->innerIndexPtr();
  const double* Av = A_->valuePtr();
  for (int j = 0; j < n_; ++j) {
    double acc = 0.0;
    const double xj = sx[j];
    for (int k = Ap[j]; k < Ap[j + 1]; ++k) {
      acc += Av[k] * sz[Ai[k]];
      res_z[Ai[k]] -= Av[k] * xj;
    }
    res_x[j] -= acc;
  }
  // res_z += H sz (K₀'s (2,2) block is −H).
  for (int i : nn_rows_) res_z[i] += h_[i] * sz[i];
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k], r0 = L.soc_row[k];
    const double* w = w_.data() + L.soc_w_offset[k];
    double* t = soc_tmp_.data();
    soc_mul_W(w, eta_[k], d, sz + r0, t);
    soc_mul_W(w, eta_[k], d, t, t);
    for (int r = 0; r < d; ++r) res_z[r0 + r] += t[r];
  }
  return std::max(inf_norm(res_x, n_), inf_norm(res_z, m_));
}

KktStatus DenseKkt::solve(std::span<const double> rhs_x, std::span<const double> rhs_z,
                          std::span<double> dx, std::span<double> dz) noexcept {
  if (!factored_) return KktStatus::SolveError;
  double* sx = dx.data();
  double* sz = dz.data();
  reduced_solve(rhs_x.data(), rhs_z.data(), sx, sz);
  if (settings_.iterative_refinement) {
    const double rhs_norm = std::max(inf_norm(rhs_x.data(), n_), inf_norm(rhs_z.data(), m_));
    const double tol =
        settings_.iterative_refinement_abstol + settings_.iterative_refinement_reltol * rhs_norm;
    double norm = residual(rhs_x.data(), rhs_z.data(), sx, sz, res_x_.data(), res_z_.data());
    for (int it = 0; it < settings_.iterative_refinement_max_iter && norm > tol; ++it) {
      reduced_solve(res_x_.data(), res_z_.data(), cor_x_.data(), cor_z_.data());
      for (int j = 0; j < n_; ++j) try_x_[j] = sx[j] + cor_x_[j];
      for (int i = 0; i < m_; ++i) try_z_[i] = sz[i] + cor_z_[i];
      const double new_norm = residual(rhs_x.data(), rhs_z.data(), try_x_.data(), try_z_.data(),
                                       try_rx_.data(), try_rz_.data());
      if (!(new_norm < norm)) break;  // no improvement: keep the previous solution
      for (int j = 0; j < n_; ++j) sx[j] = try_x_[j];
      for (int i = 0; i < m_; ++i) sz[i] = try_z_[i];
      res_x_.swap(try_rx_);
      res_z_.swap(try_rz_);
      const double ratio = norm / new_norm;
      norm = new_norm;
      if (ratio < settings_.iterative_refinement_stop_ratio) break;
    }
  }
  for (int j = 0; j < n_; ++j)
    if (!std::isfinite(sx[j])) return KktStatus::SolveError;
  for (int i = 0; i < m_; ++i)
    if (!std::isfinite(sz[i])) return KktStatus::SolveError;
  return KktStatus::Ok;
}

}  // namespace hoclbf::conic::detail
