// Solver::Impl: the interior-point method's data, iterate and workspace, shared by the
// translation units of hoclbf::conic::Solver (not a public header).
//
//   solver.cpp              public API: setup (allocates), update_*, solve, accessors
//   solver_validate.cpp     setup's checks of Problem and Settings
//   solver_iteration.cpp    the predictor–corrector iteration run() and its Newton steps
//   solver_termination.cpp  unscaled metrics, stopping tests, certificates, the Result
//   solver_classify.cpp     certificates of stalled solves: unbounded lines, inconsistent
//                           equality rows (least-squares residuals of the data)
//
// Algorithm summary and every constant: docs/conic.md.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string_view>
#include <vector>

#include "cones.hpp"
#include "equilibration.hpp"
#include "hoclbf/conic/solver.hpp"
#include "kkt.hpp"

namespace hoclbf::conic {

namespace detail {

/// Throw InvalidProblem naming the first invalid field and index (solver_validate.cpp).
void validate(const Problem& p);
void validate(const Settings& s);
/// Throw InvalidProblem unless P is positive semidefinite within kPsdTolerance
/// (solver_validate.cpp; docs/conic.md §Problem checks).
void validate_psd(const Problem& p);
/// The relative tolerance of the P ⪰ 0 checks: setup factors P + δI, δ = this·‖P‖∞, and
/// update_P rejects a diagonal entry below −this·n·max|P_ij| (a necessary condition).
inline constexpr double kPsdTolerance = 1e-9;

}  // namespace detail

struct Solver::Impl {
  using VectorXd = Eigen::VectorXd;

  Problem prob;  // unscaled data as last given
  Settings settings;
  bool is_setup = false;
  int n = 0, m = 0;
  detail::ConeLayout layout;
  int degree = 0;

  // Invalid-data flags per field, set by update_*() with bad numbers.
  bool bad_P = false, bad_q = false, bad_A = false, bad_b = false;
  std::string_view bad_message;
  bool data_changed = true;

  detail::Equilibration eq;  // scaled data Ps, qs, As, bs and D, E, c
  std::unique_ptr<detail::KktSolver> kkt;
  detail::ConeWork cw;
  bool has_P = false;

  // Iterate (scaled) and workspace.
  VectorXd x, z, s;
  double tau = 1.0, kappa = 1.0;
  VectorXd Px, Atz, Ax, rx, rz;
  VectorXd x1, z1, x2, z2, v_n, Pv_n;
  VectorXd dx, dz, ds, dx_a, dz_a, ds_a;
  // The affine-step trial's iterate and its residual vectors (affine_step_solves swaps them in).
  VectorXd x_t, z_t, s_t, Px_t, Atz_t, Ax_t, rx_t, rz_t;
  VectorXd rhs_x, rhs_z, neg_q, d_s, t1, t2, t3;
  double rtau = 0.0, xPx = 0.0, qx_dot = 0.0, bz_dot = 0.0;  // compute_residuals()

  // Termination metrics (unscaled).
  struct Metrics {
    double pcost, dcost, res_primal, res_dual, gap_abs, gap_rel, ktratio;
    double pres_abs, dres_abs;
    double bz_t, zt_norm, Atz_t_norm;             // primal infeasibility, unnormalised z̃
    double qx_t, xt_norm, Px_t_norm, Axs_t_norm;  // dual infeasibility, unnormalised x̃
  } met{};

  Result result;

  // Classification of stalled solves (solver_classify.cpp). Dense least-squares workspace,
  // allocated at setup when the problem is small enough (kClassifyMaxEntries), else empty.
  bool classify_dense = false;
  int m_eq = 0;  // zero-cone rows
  VectorXd cls_B, cls_c, cls_norms, cls_beta, cls_d, cls_qs;
  Result cls_saved;         // a dual infeasibility certificate kept across the feasibility solve
  bool in_rerun = false;    // run() called by classify() for the feasibility problem (q = 0)
  std::vector<int> eq_pos;  // per row: its index among the zero-cone rows, or −1
  std::vector<int> P_diag_pos;  // index in P's values of each stored diagonal entry

  void allocate();
  void allocate_classification();
  /// dual_found: the Result holds a dual infeasibility certificate of the iteration; otherwise
  /// the iteration stopped without an answer. True when the Result is final.
  bool classify(bool dual_found) noexcept;
  Status certify_zero_rows() noexcept;
  void write_line_certificate(Status status) noexcept;
  void compute_residuals() noexcept;
  void compute_costs() noexcept;
  void compute_norms() noexcept;
  void compute_metrics() noexcept;
  bool test_solved(double gap_abs, double gap_rel, double feas, double ktratio) const noexcept;
  bool test_primal_infeasible(double abs_tol, double rel_tol) const noexcept;
  bool test_dual_infeasible(double abs_tol, double rel_tol) const noexcept;
  Status equality_certificate() noexcept;
  bool initial_point() noexcept;
  bool affine_step_solves(double step, double dtau, double dkappa) noexcept;
  bool direction_finish(double eta_res, double d_kappa, double den, double& dtau,
                        double& dkappa) noexcept;
  double step_length(double dtau, double dkappa) const noexcept;
  void write_result(Status status) noexcept;
  void print_header() const;
  void print_iteration(int iter, double mu, double step, bool predictor_only = false) const;
  const Result& run() noexcept;
};

}  // namespace hoclbf::conic
