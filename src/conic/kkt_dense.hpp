// Dense KKT backend for small problems (control-step size, n ≈ 15, m ≈ 31).
//
//   DenseKkt kkt;  kkt.setup(P, A, layout, s);  kkt.update_scaling(h);  kkt.factor();
//   kkt.solve(rx, rz, dx, dz);
//
// The inequality rows (Nonnegative, SecondOrder) are eliminated, the zero-cone rows kept:
//
//   [ P + εI + Σ A_kᵀ H_k⁻¹ A_k    A_eqᵀ ] [dx  ]   [ r_x + Σ A_kᵀ H_k⁻¹ r_z,k ]
//   [ A_eq                         −εI   ] [dz_eq] = [ r_z,eq                   ]
//
// then dz_k = H_k⁻¹ (A_k dx − r_z,k). The (n + m_eq) quasi-definite matrix is factored by an
// unpivoted dense LDLᵀ with dynamic regularisation of wrong-signed/tiny pivots, and every solve is
// refined against the full unregularised K₀ (contract in kkt.hpp). The SOC term is formed as
// BᵀB, B = W_k⁻¹ A_k, so it is positive semidefinite by construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kkt.hpp"

namespace hoclbf::conic::detail {

class DenseKkt final : public KktSolver {
 public:
  KktStatus setup(const SparseMatrix& P, const SparseMatrix& A, const ConeLayout& layout,
                  const KktSettings& settings) override;
  KktStatus update_values() noexcept override;
  KktStatus update_scaling(const ConeScaling& scaling) noexcept override;
  KktStatus factor() noexcept override;
  KktStatus solve(std::span<const double> rhs_x, std::span<const double> rhs_z,
                  std::span<double> dx, std::span<double> dz) noexcept override;
  Backend kind() const noexcept override { return Backend::Dense; }

 private:
  // One solve with the regularised factor: (rx, rz) → (dx, dz).
  void reduced_solve(const double* rx, const double* rz, double* dx, double* dz) noexcept;
  // r = rhs − K₀ sol; returns ‖r‖∞.
  double residual(const double* rhs_x, const double* rhs_z, const double* sx, const double* sz,
                  double* res_x, double* res_z) const noexcept;
  // out = H_k⁻¹ v on SOC block k (v, out point at the block).
  void soc_hinv(int k, const double* v, double* out) const noexcept;

  const SparseMatrix* P_ = nullptr;
  const SparseMatrix* A_ = nullptr;
  const ConeLayout* layout_ = nullptr;
  KktSettings settings_;
  int n_ = 0, m_ = 0, neq_ = 0, N_ = 0;

  std::vector<int> eq_rows_;  // zero-cone rows, in order
  std::vector<int> nn_rows_;  // nonnegative rows
  // CSR copy of A (rows sorted by column) for row-wise outer products.
  std::vector<int> row_ptr_, col_idx_, csc_to_csr_;
  std::vector<double> row_val_;
  // Column support (sorted) of each SOC block, and the dense B = W⁻¹A_k workspace.
  std::vector<int> soc_supp_ptr_, soc_supp_;
  std::vector<int> col_slot_;  // column → slot within the current support, workspace
  Eigen::MatrixXd B_;

  // Current scaling: H on nonnegative rows and its inverse; SOC η², w̄, dense H.
  std::vector<double> h_, hinv_;
  std::vector<double> eta2_, eta_, inv_eta_, w_, soc_H_;
  mutable std::vector<double> soc_tmp_;

  Eigen::MatrixXd M_;  // lower triangle: K̃ reduced, then L (unit diagonal implied)
  Eigen::VectorXd D_, Dinv_;
  Eigen::VectorXd y_;  // reduced rhs / solution
  Eigen::VectorXd tmp_col_, tmp_m_;
  Eigen::VectorXd res_x_, res_z_, cor_x_, cor_z_, try_x_, try_z_, try_rx_, try_rz_;
  bool factored_ = false;
};

}  // namespace hoclbf::conic::detail
