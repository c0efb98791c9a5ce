// Dense KKT backend for small problems (control-step size, n ≈ 15, m ≈ 31).
//
//   DenseKkt kkt;  kkt.setup(P, A, layout, s);  kkt.update_scaling(h);  kkt.factor();
//   kkt.solve(rx, rz, dx, dz);
//
// The inequality rows (Nonnegative, SecondOrder) are eliminated, the zero-cone rows kept:
//
//   [ P + Σ A_kᵀ H_k⁻¹ A_k    A_eqᵀ ] [dx  ]   [ r_x + Σ A_kᵀ H_k⁻¹ r_z,k ]
//   [ A_eq                    −εI   ] [dz_eq] = [ r_z,eq                   ]
//
// then dz_k = H_k⁻¹ (A_k dx − r_z,k). The (n + m_eq) quasi-definite matrix is factored by an
// unpivoted dense LDLᵀ with dynamic regularisation of wrong-signed/tiny pivots. The SOC term is
// formed as BᵀB, B = W_k⁻¹ A_k, so it is positive semidefinite by construction.
//
// The x block gets no static ε (it is positive semidefinite by construction; a (near-)singular
// pivot is replaced by dynamic regularisation). When the factor is of M₀ + diag(pert) with
// pert ≠ 0 (the −ε of the equality rows, replaced pivots), each solve first takes one exact
// refinement step of the reduced system (its residual is diag(pert)·y). It is then refined
// against the full unregularised K₀ (contract in kkt.hpp), unless the a-priori error estimate
// u·max|D|/min|D| + (‖pert‖/min|D|)² is below kSkipRefine. Refining
// only the reduced system (against its own unregularised matrix) is not enough: forming
// P + Σ A_kᵀH_k⁻¹A_k in floating point loses the small eigen-directions when H⁻¹ is large
// near the end of a solve, and the IPM then stalls short of 1e-8.
//
// Even that refinement stalls when the reduced matrix is too ill-conditioned to be a useful
// preconditioner (LPs in their last iterations: H⁻¹ spans 1e-8 … 1e8 over the rows, so
// P + Σ AᵀH⁻¹A carries a relative error of order u·κ ≈ 1). When a solve ends above the
// refinement tolerance, the backend factors the full (n + m) K̃ once for the current scaling by
// LU with partial pivoting (backward stable on the augmented system, whatever the spread of H)
// and answers this and the remaining solves of the iteration with it. At control-step sizes it
// runs in a few of the last iterations of some instances (the constant solve [−q; b]).
//
// Sources: kkt_dense.cpp (setup, values, scaling, the reduced factorisation), kkt_dense_solve.cpp
// (reduction, recovery, refinement against K₀), kkt_dense_full.cpp (the full-K̃ fallback) and
// kkt_dense_ldl.{hpp,cpp} (the dense LDLᵀ kernels).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kkt.hpp"
#include "kkt_dense_ldl.hpp"
#include "row_buckets.hpp"

namespace hoclbf::conic::detail {

// See DenseKkt::factor: a reduced solve whose estimated relative error is below this skips the
// K₀ residual check (the check costs as much as the solve itself) unless its SOC rows' residual
// exceeds it (refine_reduced_answer). The estimate can undershoot (the pivot spread is only a
// lower bound of the condition number), so the threshold is no looser than the default
// refinement tolerance (abstol 1e-12): a looser one lets too inaccurate directions through in
// the last iterations.
inline constexpr double kSkipRefine = 1e-12;

class DenseKkt final : public KktSolver {
 public:
  KktStatus setup(const SparseMatrix& P, const SparseMatrix& A, const ConeLayout& layout,
                  const KktSettings& settings) override;
  KktStatus update_values() noexcept override;
  KktStatus update_scaling(const ConeScaling& scaling) noexcept override;
  KktStatus factor() noexcept override;
  KktStatus solve(std::span<const double> rhs_x, std::span<const double> rhs_z,
                  std::span<double> dx, std::span<double> dz) noexcept override;
  KktStatus solve2(std::span<const double> rhs1_x, std::span<const double> rhs1_z,
                   std::span<double> dx1, std::span<double> dz1, std::span<const double> rhs2_x,
                   std::span<const double> rhs2_z, std::span<double> dx2,
                   std::span<double> dz2) noexcept override;
  Backend kind() const noexcept override { return Backend::Dense; }

 private:
  // y = [r_x + Σ A_kᵀ H_k⁻¹ r_z,k; r_z,eq] (reduced right-hand side).
  void reduce_rhs(const double* rx, const double* rz, double* y) noexcept;
  // v ← L⁻ᵀ D⁻¹ L⁻¹ v with the regularised factor.
  void factor_solve(double* v) const noexcept;
  // dx = v_x, dz_eq = v_eq, dz_k = H_k⁻¹ (A_k dx − r_z,k) on the eliminated rows.
  void recover(const double* v, const double* rz, double* dx, double* dz) noexcept;
  // One solve with the regularised factor: (rx, rz) → (dx, dz).
  // remove_perturbation adds one exact reduced refinement step (see reduced_solve).
  void reduced_solve(const double* rx, const double* rz, double* dx, double* dz,
                     bool remove_perturbation) noexcept;
  // reduced_solve(…, true) of two right-hand sides in one sweep (same answers).
  void reduced_solve2(const double* rx1, const double* rz1, double* dx1, double* dz1,
                      const double* rx2, const double* rz2, double* dx2, double* dz2) noexcept;
  // After a reduced solve: the K₀ check and refinement, and the full-K̃ fallback.
  // ax_minus_rhs: A sx − rhs_z from that solve's recover().
  KktStatus refine_reduced_answer(const double* rhs_x, const double* rhs_z, double* sx, double* sz,
                                  const double* ax_minus_rhs) noexcept;
  // max |K₀ residual| over the SOC rows of a reduced answer (ax_minus_rhs: A dx − rhs_z); rhs_max
  // gets max |rhs_z| over those rows.
  double soc_rows_residual(const double* sz, const double* rhs_z, const double* ax_minus_rhs,
                           double& rhs_max) noexcept;
  // Solve and refine (to tol) with the full K̃; when reduced_norm is finite, alt_x_/alt_z_ hold
  // a reduced answer of that K₀ residual and the better one is kept.
  KktStatus refined_full_solve(const double* rhs_x, const double* rhs_z, double* sx, double* sz,
                               double tol, double reduced_norm) noexcept;
  // r = rhs − K₀ sol; returns ‖r‖∞. ax_minus_rhs: A sx − rhs_z when already known, or nullptr.
  double residual(const double* rhs_x, const double* rhs_z, const double* sx, const double* sz,
                  double* res_x, double* res_z, const double* ax_minus_rhs) const noexcept;
  // out = H_k⁻¹ v on SOC block k (v, out point at the block).
  void soc_hinv(int k, const double* v, double* out) const noexcept;
  // out = H⁻¹ v on the eliminated (nonnegative and SOC) rows; other rows untouched.
  void apply_hinv(const double* v, double* out) const noexcept;
  // The same for two vectors in one pass (paired solves).
  void apply_hinv2(const double* v1, const double* v2, double* out1, double* out2) const noexcept;
  // Fallback (see factor_full): LU with partial pivoting of the full regularised K̃.
  bool factor_full() noexcept;
  double static_epsilon() const noexcept;
  KktStatus finite_or_error(const double* sx, const double* sz) const noexcept;
  void full_solve(const double* rx, const double* rz, double* dx, double* dz) noexcept;
  // Refines (sx, sz) against K₀ with `full` picking the factor; returns the final ‖r‖∞.
  double refine(const double* rhs_x, const double* rhs_z, double* sx, double* sz, double norm,
                double tol, bool full) noexcept;

  const SparseMatrix* P_ = nullptr;
  const SparseMatrix* A_ = nullptr;
  const ConeLayout* layout_ = nullptr;
  KktSettings settings_;
  int n_ = 0, m_ = 0, neq_ = 0, N_ = 0;

  std::vector<int> eq_rows_;    // zero-cone rows, in order
  std::vector<int> nn_rows_;    // nonnegative rows
  std::vector<int> nn_ranges_;  // [begin, end) pairs of the Nonnegative blocks
  // CSR copy of A (rows sorted by column) for row-wise outer products.
  std::vector<int> row_ptr_, col_idx_, csc_to_csr_;
  std::vector<double> row_val_;
  RowBuckets csr_rows_;  // rows of A (CSR above): A x
  RowBuckets csc_cols_;  // columns of A (A's own CSC): Aᵀ z
  // Nonnegative-row outer products grouped by target entry of M (see setup()): per product
  // e its row, CSR positions p ≤ q and a_p·a_q; per group its target index in M. Groups of
  // one product come first (pair_singles_ of them) and are summed without an inner loop.
  std::vector<int> pair_row_, pair_p_, pair_q_, pair_group_ptr_, pair_target_;
  std::vector<double> pair_prod_;
  int pair_singles_ = 0;
  // P scattered into M's lower triangle (M's starting value in factor()) and max |P_jj|,
  // refreshed by update_values().
  Eigen::MatrixXd P_image_;
  double p_max_diag_ = 0.0;
  bool p_diagonal_ = false;  // every stored entry of P is on its diagonal (setup())
  // Column support (sorted) of each SOC block, and the dense B = W⁻¹A_k workspace.
  std::vector<int> soc_supp_ptr_, soc_supp_;
  std::vector<int> col_slot_;  // column → slot within the current support, workspace
  Eigen::MatrixXd B_;
  // Each SOC block's rows of A, dense on the block's column support (d × ns, column-major,
  // leading dimension B_.rows()), rebuilt by update_values(): factor() reads them from here.
  std::vector<double> soc_A_dense_;
  std::vector<int> soc_A_off_;

  // Current scaling: H on nonnegative rows and its inverse; SOC η², w̄, dense H.
  std::vector<double> h_, hinv_;
  std::vector<double> eta2_, eta_, inv_eta_, inv_1pw0_, w_, soc_H_;

  // N×N column-major (+ 4 entries the blocked factor may read): lower triangle K̃ reduced, then
  // L (unit diagonal implied) unless the blocked kernel keeps L in Lt_.
  Eigen::VectorXd M_;
  // Lᵀ column-major (= L row by row) for an axpy back substitution, or the blocked kernel's
  // padded L and U (ldl_factor).
  Eigen::VectorXd Lt_;
  Eigen::VectorXd D_, Dinv_;
  Eigen::VectorXd pert_;     // factor = M₀ + diag(pert_) (static ±ε, replaced pivots)
  Eigen::VectorXd red_cor_;  // reduced correction workspace
  Eigen::VectorXd y_;        // reduced rhs
  Eigen::VectorXd tmp_col_;
  mutable Eigen::VectorXd tmp_m_;
  Eigen::VectorXd t_eq_;  // H⁻¹ r_z in reduce_rhs; 0 on equality rows, never written there
  Eigen::VectorXd res_x_, res_z_, cor_x_, cor_z_, try_x_, try_z_, try_rx_, try_rz_;
  // Full (n + m) K̃ and its LU factors, built only when the reduced solve cannot reach the
  // refinement tolerance (see factor_full); valid until the next factor().
  Eigen::MatrixXd K_;
  std::vector<int> piv_;
  Eigen::VectorXd full_v_, alt_x_, alt_z_;
  double eps_ = 0.0;
  bool full_ready_ = false;
  bool reduced_ok_ = true;
  double est_rel_error_ = 0.0;       // a-priori relative error estimate of a reduced solve
  bool skip_refine_ = false;         // see factor(): the a-priori error estimate is below tolerance
  bool check_soc_rows_ = false;      // some κ(H_k) is large (update_scaling)
  bool has_pert_ = true;             // the factor is of M₀ + diag(pert) with pert ≠ 0
  LdlFactorFn factor_fn_ = nullptr;  // LDLᵀ kernels for N_ (unrolled when N_ ≤ kFixedMax)
  LdlSolveFn solve_fn_ = nullptr;
  LdlSolve2Fn solve2_fn_ = nullptr;
  Eigen::VectorXd y2_, tmp_m2_, t_eq2_;  // second right-hand side of reduced_solve2
  bool factored_ = false;
};

}  // namespace hoclbf::conic::detail
