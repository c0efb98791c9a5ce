// Ruiz equilibration of the KKT matrix [P Aᵀ; A 0] plus cost scaling (docs/conic.md
// §Equilibration). Scaled data: P̂ = c D P D, q̂ = c D q, Â = E A D, b̂ = E b, with E uniform on
// each second-order cone so the cones are preserved. Recovery: x = D x̂, s = E⁻¹ ŝ, z = E ẑ / c.
//
//   Equilibration eq;  eq.setup(problem, layout);      // allocates, copies patterns
//   eq.compute(problem, layout, settings);             // allocation-free, every data change
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kkt.hpp"
#include "row_buckets.hpp"

namespace hoclbf::conic::detail {

struct Equilibration {
  SparseMatrix Ps, As;                ///< scaled P (upper) and A, same patterns as the problem's
  Eigen::VectorXd qs, bs;             ///< scaled q, b
  Eigen::VectorXd D, E;               ///< variable and constraint scalings
  Eigen::VectorXd Dinv, Einv;         ///< 1/D, 1/E
  double cost_scale = 1.0;            ///< c
  double q_norm = 0.0, b_norm = 0.0;  ///< ‖q‖∞, ‖b‖∞ of the unscaled data
  int passes = 0;                     ///< Ruiz passes the last compute() ran

  void setup(const Problem& problem, const ConeLayout& layout);
  /// As row by row: row i spans [row_ptr[i], row_ptr[i + 1]); per position its column and its
  /// index in As's values (columns ascending within a row).
  const std::vector<int>& row_ptr() const noexcept { return row_ptr_; }
  const std::vector<int>& row_col() const noexcept { return row_col_; }
  const std::vector<int>& row_src() const noexcept { return row_src_; }
  /// Every stored entry of P is on its diagonal (pattern property, fixed at setup()).
  bool P_is_diagonal() const noexcept { return p_diagonal_; }
  /// As's rows (the CSR above) and columns grouped by length, for folds over them.
  const RowBuckets& row_buckets() const noexcept { return a_rows_; }
  const RowBuckets& col_buckets() const noexcept { return a_cols_; }
  void compute(const Problem& problem, const ConeLayout& layout, const Settings& s) noexcept;

 private:
  Eigen::VectorXd dwork_, ework_;
  // A's entries row by row: row_ptr_ (m + 1) and, per CSR position, its index in As's values,
  // so that the row maxima are register maxima instead of scattered ones.
  std::vector<int> row_ptr_, row_col_, row_src_;
  RowBuckets a_rows_, a_cols_;      // A's rows (the CSR above) and columns, grouped by length
  std::vector<int> a_col_, p_col_;  // column of each stored entry of A and of P
  bool p_diagonal_ = false;
};

}  // namespace hoclbf::conic::detail
