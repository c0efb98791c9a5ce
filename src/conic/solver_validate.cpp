// Setup-time validation of Problem and Settings: every error names the field and index.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "solver_impl.hpp"

namespace hoclbf::conic::detail {

namespace {

using Eigen::VectorXd;

std::string fmt_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

[[noreturn]] void fail(const std::string& what) {
  throw InvalidProblem(what);
}

void check_finite_vector(const VectorXd& v, const char* name) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(std::string("Problem.") + name + "[" + std::to_string(i) + "] = " + fmt_value(v[i]) +
           " is not finite");
}

void check_finite_matrix(const SparseMatrix& M, const char* name) {
  for (int j = 0; j < M.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(M, j); it; ++it)
      if (!std::isfinite(it.value()))
        fail(std::string("Problem.") + name + "(" + std::to_string(it.row()) + ", " +
             std::to_string(it.col()) + ") = " + fmt_value(it.value()) + " is not finite");
}

}  // namespace

void validate(const Problem& p) {
  const auto n = p.q.size();
  if (n < 1) fail("Problem.q: the problem needs at least one variable (q has 0 entries)");
  if (p.P.rows() != n || p.P.cols() != n)
    fail("Problem.P: is " + std::to_string(p.P.rows()) + "x" + std::to_string(p.P.cols()) +
         " but q has " + std::to_string(n) + " entries (P must be n x n)");
  if (p.A.cols() != n)
    fail("Problem.A: has " + std::to_string(p.A.cols()) + " columns but q has " +
         std::to_string(n) + " entries");
  if (p.A.rows() != p.b.size())
    fail("Problem.b: has " + std::to_string(p.b.size()) + " entries but A has " +
         std::to_string(p.A.rows()) + " rows");
  for (int j = 0; j < p.P.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(p.P, j); it; ++it)
      if (it.row() > it.col())
        fail("Problem.P(" + std::to_string(it.row()) + ", " + std::to_string(it.col()) + ") = " +
             fmt_value(it.value()) + " is below the diagonal: give the upper triangle only");
  check_finite_matrix(p.P, "P");
  check_finite_vector(p.q, "q");
  check_finite_matrix(p.A, "A");
  check_finite_vector(p.b, "b");
  long total = 0;
  for (std::size_t k = 0; k < p.cones.size(); ++k) {
    const Cone& c = p.cones[k];
    if (c.type != ConeType::Zero && c.type != ConeType::Nonnegative &&
        c.type != ConeType::SecondOrder)
      fail("Problem.cones[" + std::to_string(k) +
           "].type = " + std::to_string(static_cast<int>(c.type)) + " is not a known cone type");
    if (c.dim < 1)
      fail("Problem.cones[" + std::to_string(k) + "].dim = " + std::to_string(c.dim) +
           " must be at least 1");
    total += c.dim;
  }
  if (total != p.A.rows())
    fail("Problem.cones: dimensions add up to " + std::to_string(total) + " but A has " +
         std::to_string(p.A.rows()) + " rows");
}

// P ⪰ 0 within the tolerance: the LDLᵀ factorisation of P̃ + δI, P̃ = P/max|P_ij| (no overflow),
// δ = kPsdTolerance·‖P̃‖∞, has only positive pivots exactly when P̃ + δI is positive definite
// (Sylvester), i.e. when λ_min(P) > −kPsdTolerance·‖P‖∞. Exact PSD matrices pass with margin: the
// factorisation's backward error is about n·eps·‖P‖, and P given by rounded entries has
// eigenvalues off by about as much. Called after validate(Problem): P is square, upper, finite.
void validate_psd(const Problem& p) {
  const int n = static_cast<int>(p.q.size());
  double max_abs = 0.0;
  for (int k = 0; k < p.P.nonZeros(); ++k) max_abs = std::max(max_abs, std::abs(p.P.valuePtr()[k]));
  if (max_abs == 0.0) return;
  SparseMatrix U = p.P / max_abs;
  VectorXd row_sum = VectorXd::Zero(n);
  for (int j = 0; j < U.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(U, j); it; ++it) {
      row_sum[it.row()] += std::abs(it.value());
      if (it.row() != j) row_sum[j] += std::abs(it.value());
    }
  const double delta = kPsdTolerance * row_sum.maxCoeff();
  SparseMatrix I(n, n);
  I.setIdentity();
  const SparseMatrix S = U + delta * I;
  const Eigen::SimplicialLDLT<SparseMatrix, Eigen::Upper> ldlt(S);
  static_assert(kPsdTolerance == 1e-9, "the message below spells the tolerance");
  const std::string what =
      "Problem.P is not positive semidefinite: the LDL^T factorisation of P + delta I, delta = "
      "1e-9 * ||P||_inf = " +
      fmt_value(delta * max_abs) + ", has ";
  if (ldlt.info() != Eigen::Success) fail(what + "a zero pivot (an eigenvalue of P is -delta)");
  const VectorXd& D = ldlt.vectorD();
  for (int k = 0; k < n; ++k)
    if (!(D[k] > 0.0)) {
      const int var = ldlt.permutationPinv().indices()[k];
      fail(what + "the pivot " + fmt_value(D[k] * max_abs) + " <= 0 at variable " +
           std::to_string(var) + " (an eigenvalue of P is below -delta)");
    }
}

void validate(const Settings& s) {
  auto pos = [](double v, const char* name) {
    if (!(v > 0.0) || std::isnan(v))
      fail(std::string("Settings.") + name + " = " + fmt_value(v) + " must be positive");
  };
  if (s.max_iter < 0) fail("Settings.max_iter = " + std::to_string(s.max_iter) + " must be >= 0");
  if (!(s.time_limit_s > 0.0))
    fail("Settings.time_limit_s = " + fmt_value(s.time_limit_s) + " must be positive");
  pos(s.tol_gap_abs, "tol_gap_abs");
  pos(s.tol_gap_rel, "tol_gap_rel");
  pos(s.tol_feas, "tol_feas");
  pos(s.tol_infeas_abs, "tol_infeas_abs");
  pos(s.tol_infeas_rel, "tol_infeas_rel");
  pos(s.tol_ktratio, "tol_ktratio");
  pos(s.reduced_tol_gap_abs, "reduced_tol_gap_abs");
  pos(s.reduced_tol_gap_rel, "reduced_tol_gap_rel");
  pos(s.reduced_tol_feas, "reduced_tol_feas");
  pos(s.reduced_tol_infeas_abs, "reduced_tol_infeas_abs");
  pos(s.reduced_tol_infeas_rel, "reduced_tol_infeas_rel");
  pos(s.reduced_tol_ktratio, "reduced_tol_ktratio");
  if (!(s.max_step_fraction > 0.0 && s.max_step_fraction <= 1.0))
    fail("Settings.max_step_fraction = " + fmt_value(s.max_step_fraction) + " must be in (0, 1]");
  if (!(s.min_terminate_step_length >= 0.0 && s.min_terminate_step_length < 1.0))
    fail("Settings.min_terminate_step_length = " + fmt_value(s.min_terminate_step_length) +
         " must be in [0, 1)");
  if (s.equilibrate_max_iter < 0)
    fail("Settings.equilibrate_max_iter = " + std::to_string(s.equilibrate_max_iter) +
         " must be >= 0");
  if (!(s.equilibrate_tolerance < 1.0))
    fail("Settings.equilibrate_tolerance = " + fmt_value(s.equilibrate_tolerance) +
         " must be below 1 (negative: automatic)");
  pos(s.equilibrate_min_scaling, "equilibrate_min_scaling");
  pos(s.equilibrate_max_scaling, "equilibrate_max_scaling");
  if (s.equilibrate_min_scaling > s.equilibrate_max_scaling)
    fail("Settings.equilibrate_min_scaling = " + fmt_value(s.equilibrate_min_scaling) +
         " exceeds equilibrate_max_scaling = " + fmt_value(s.equilibrate_max_scaling));
  if (!(s.static_regularization_constant >= 0.0))
    fail("Settings.static_regularization_constant = " +
         fmt_value(s.static_regularization_constant) + " must be >= 0");
  if (!(s.static_regularization_proportional >= 0.0))
    fail("Settings.static_regularization_proportional = " +
         fmt_value(s.static_regularization_proportional) + " must be >= 0");
  pos(s.dynamic_regularization_delta, "dynamic_regularization_delta");
  if (!(s.dynamic_regularization_eps >= 0.0))
    fail("Settings.dynamic_regularization_eps = " + fmt_value(s.dynamic_regularization_eps) +
         " must be >= 0");
  if (s.iterative_refinement_max_iter < 0)
    fail("Settings.iterative_refinement_max_iter = " +
         std::to_string(s.iterative_refinement_max_iter) + " must be >= 0");
  pos(s.iterative_refinement_stop_ratio, "iterative_refinement_stop_ratio");
  if (!(s.iterative_refinement_mu_fraction < 1.0))
    fail("Settings.iterative_refinement_mu_fraction = " +
         fmt_value(s.iterative_refinement_mu_fraction) + " must be below 1 (negative: automatic)");
  if (s.dense_max_size < 0)
    fail("Settings.dense_max_size = " + std::to_string(s.dense_max_size) + " must be >= 0");
}

}  // namespace hoclbf::conic::detail
