// Dense KKT backend (kkt_dense.hpp): the fallback for scalings under which the reduced matrix is
// too ill-conditioned — the full (n + m) K̃, LU-factored with partial pivoting, and its solve.
#include <cmath>
#include <utility>

#include "kkt_dense.hpp"

namespace hoclbf::conic::detail {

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

}  // namespace hoclbf::conic::detail
