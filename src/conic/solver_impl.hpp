// Solver::Impl: the interior-point method's data, iterate and workspace, shared by the
// translation units of hoclbf::conic::Solver (not a public header).
//
//   solver.cpp              public API: setup (allocates), update_*, solve, accessors
//   solver_validate.cpp     setup's checks of Problem and Settings
//   solver_iteration.cpp    the predictor–corrector iteration run() and its Newton steps
//   solver_termination.cpp  unscaled metrics, stopping tests, certificates, the Result
//
// Algorithm summary and every constant: docs/conic.md.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string_view>

#include "cones.hpp"
#include "equilibration.hpp"
#include "hoclbf/conic/solver.hpp"
#include "kkt.hpp"

namespace hoclbf::conic {

namespace detail {

/// Throw InvalidProblem naming the first invalid field and index (solver_validate.cpp).
void validate(const Problem& p);
void validate(const Settings& s);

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

  void allocate();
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
