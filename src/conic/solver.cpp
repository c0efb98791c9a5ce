// Primal–dual interior-point method on the homogeneous embedding with a quadratic objective
// (Clarabel: Goulart & Chen 2024). Algorithm summary and every constant: docs/conic.md.
#include "hoclbf/conic/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "cones.hpp"
#include "equilibration.hpp"
#include "kkt.hpp"

namespace hoclbf::conic {

std::string_view to_string(Status status) {
  switch (status) {
    case Status::Unsolved:
      return "unsolved";
    case Status::Solved:
      return "solved";
    case Status::AlmostSolved:
      return "almost_solved";
    case Status::PrimalInfeasible:
      return "primal_infeasible";
    case Status::AlmostPrimalInfeasible:
      return "almost_primal_infeasible";
    case Status::DualInfeasible:
      return "dual_infeasible";
    case Status::AlmostDualInfeasible:
      return "almost_dual_infeasible";
    case Status::MaxIterations:
      return "max_iterations";
    case Status::TimeLimit:
      return "time_limit";
    case Status::NumericalError:
      return "numerical_error";
    case Status::InvalidData:
      return "invalid_data";
  }
  return "unknown";
}

bool is_solved(Status status) {
  return status == Status::Solved || status == Status::AlmostSolved;
}
bool is_infeasible(Status status) {
  return status == Status::PrimalInfeasible || status == Status::AlmostPrimalInfeasible;
}

namespace {

using detail::ConeLayout;
using detail::ConeWork;
using detail::KktStatus;
using Eigen::VectorXd;

// Automatic values of Settings::equilibrate_tolerance and iterative_refinement_mu_fraction on
// the dense backend (docs/conic.md §Measured figures: on the control step they cut the Ruiz
// passes from 10 to 4.5 and the K₀ refinement steps by three quarters, all 10,000 instances
// still solved). The sparse backend keeps 0 for both: its solves dominate its time, and with
// either set, 1 to 3 of the 91 sparse CVXOPT problems ended almost_solved.
constexpr double kDenseEquilibrateTolerance = 0.1;
constexpr double kDenseRefinementMuFraction = 1e-2;
// The constant solve's looser floor (run(), docs/conic.md §KKT backends): floor·τ/(10·|Δτ|) from
// the last iteration's Δτ, at most 10³·floor. Control step: safety 1 / 3 / 10 / 30 re-solved in
// 18,472 / 7,808 / 2,402 / 777 of its 92,270 iterations; 10 saves the most (2.6 % of the
// instructions), a cap of 10² saves 1.6 %, 10⁴ 2.9 %. Every variant solved all 10,000.
constexpr double kConstantFloorSafety = 10.0;
constexpr double kMaxConstantFloorScale = 1e3;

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

// y = P x with P symmetric given by its upper triangle (eq.Ps).
void sym_mul(const detail::Equilibration& eq, const double* x, double* y) noexcept {
  const SparseMatrix& P = eq.Ps;
  const int n = static_cast<int>(P.cols());
  for (int j = 0; j < n; ++j) y[j] = 0.0;
  const int* Pp = P.outerIndexPtr();
  const int* Pi = P.innerIndexPtr();
  const double* Pv = P.valuePtr();
  if (eq.P_is_diagonal()) {
    // The general loop's y_j = (0 + P_jj x_j) + 0, without its per-column branch.
    for (int k = 0; k < static_cast<int>(P.nonZeros()); ++k)
      y[Pi[k]] = (0.0 + Pv[k] * x[Pi[k]]) + 0.0;
    return;
  }
  for (int j = 0; j < n; ++j) {
    double acc = 0.0;
    for (int k = Pp[j]; k < Pp[j + 1]; ++k) {
      const int i = Pi[k];
      y[i] += Pv[k] * x[j];
      if (i != j) acc += Pv[k] * x[i];
    }
    y[j] += acc;
  }
}

// y = A x row by row (a register sum per row; scattering over the columns stalled on
// store-to-load forwarding, since consecutive columns hit the same rows) and w = Aᵀ z column by
// column, both through the length-grouped rows of row_buckets.hpp. The additions per entry are
// in the same order as a column sweep's.
void a_mul_both(const detail::Equilibration& eq, const double* x, const double* z, double* y,
                double* w) noexcept {
  const SparseMatrix& A = eq.As;
  const double* __restrict Av = A.valuePtr();
  const int* __restrict rc = eq.row_col().data();
  const int* __restrict rs = eq.row_src().data();
  const auto zero = [](int) { return 0.0; };
  const auto add = [](double acc, double t) { return acc + t; };
  eq.row_buckets().fold(y, zero, add, [&](int p) { return Av[rs[p]] * x[rc[p]]; });
  eq.col_buckets().gather(A.innerIndexPtr(), Av, z, w, zero, add);
}

double dot(const double* a, const double* b, int len) noexcept {
  double r = 0.0;
  for (int i = 0; i < len; ++i) r += a[i] * b[i];
  return r;
}

std::span<const double> cs(const VectorXd& v) noexcept {
  return {v.data(), static_cast<std::size_t>(v.size())};
}
std::span<double> ms(VectorXd& v) noexcept {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

}  // namespace

struct Solver::Impl {
  Problem prob;  // unscaled data as last given
  Settings settings;
  bool is_setup = false;
  int n = 0, m = 0;
  ConeLayout layout;
  int degree = 0;

  // Invalid-data flags per field, set by update_*() with bad numbers.
  bool bad_P = false, bad_q = false, bad_A = false, bad_b = false;
  std::string_view bad_message;
  bool data_changed = true;

  detail::Equilibration eq;  // scaled data Ps, qs, As, bs and D, E, c
  std::unique_ptr<detail::KktSolver> kkt;
  ConeWork cw;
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

void Solver::Impl::allocate() {
  x.setZero(n);
  z.setZero(m);
  s.setZero(m);
  Px.setZero(n);
  Atz.setZero(n);
  Ax.setZero(m);
  rx.setZero(n);
  rz.setZero(m);
  x1.setZero(n);
  z1.setZero(m);
  x2.setZero(n);
  z2.setZero(m);
  v_n.setZero(n);
  Pv_n.setZero(n);
  dx.setZero(n);
  dz.setZero(m);
  ds.setZero(m);
  dx_a.setZero(n);
  dz_a.setZero(m);
  ds_a.setZero(m);
  x_t.setZero(n);
  z_t.setZero(m);
  s_t.setZero(m);
  Px_t.setZero(n);
  Atz_t.setZero(n);
  Ax_t.setZero(m);
  rx_t.setZero(n);
  rz_t.setZero(m);
  rhs_x.setZero(n);
  rhs_z.setZero(m);
  neg_q.setZero(n);
  d_s.setZero(m);
  t1.setZero(m);
  t2.setZero(m);
  t3.setZero(m);
  result.x.setZero(n);
  result.s.setZero(m);
  result.z.setZero(m);
  cw.resize(layout);
}

// Residuals of the homogeneous embedding (docs/conic.md §Embedding), scaled data:
//   r_x = P x + Aᵀz + q τ,  r_z = A x + s − b τ,  r_τ = qᵀx + bᵀz + κ + xᵀPx/τ.
void Solver::Impl::compute_residuals() noexcept {
  sym_mul(eq, x.data(), Px.data());
  a_mul_both(eq, x.data(), z.data(), Ax.data(), Atz.data());
  // The dot products are summed in index order within the same passes (as dot() would).
  double xpx = 0.0, qx = 0.0, bz = 0.0;
  for (int j = 0; j < n; ++j) {
    rx[j] = Px[j] + Atz[j] + eq.qs[j] * tau;
    xpx += x[j] * Px[j];
    qx += eq.qs[j] * x[j];
  }
  for (int i = 0; i < m; ++i) {
    rz[i] = Ax[i] + s[i] - eq.bs[i] * tau;
    bz += eq.bs[i] * z[i];
  }
  xPx = xpx;
  qx_dot = qx;
  bz_dot = bz;
  rtau = qx + bz + kappa + xPx / tau;
}

// Unscaled metrics: x = D x̂/τ, s = E⁻¹ŝ/τ, z = E ẑ/(cτ) (docs/conic.md §Termination). The
// costs, the gap and κ/τ come from compute_residuals()' dot products; the residual and iterate
// norms take a pass over x, s, z (compute_norms), needed only when a stopping test can pass.
void Solver::Impl::compute_costs() noexcept {
  const double c = eq.cost_scale, it = 1.0 / tau;
  const double xPx_u = xPx * it * it / c;
  met.pcost = 0.5 * xPx_u + qx_dot * it / c;
  met.dcost = -0.5 * xPx_u - bz_dot * it / c;
  met.gap_abs = std::abs(met.pcost - met.dcost);
  met.gap_rel = met.gap_abs / std::max(1.0, std::min(std::abs(met.pcost), std::abs(met.dcost)));
  met.ktratio = kappa / tau;
  // Unnormalised certificate candidates z̃ = E ẑ / c and x̃ = D x̂ (τ → 0 on infeasible problems).
  met.bz_t = bz_dot / c;
  met.qx_t = qx_dot / c;
}

void Solver::Impl::compute_norms() noexcept {
  const double c = eq.cost_scale, it = 1.0 / tau;
  const VectorXd& D = eq.D;
  const VectorXd& E = eq.E;
  const VectorXd& Di = eq.Dinv;
  const VectorXd& Ei = eq.Einv;
  double nx = 0.0, ns = 0.0, nz = 0.0, np = 0.0, nd = 0.0;
  double Px_t = 0.0, Axs_t = 0.0, Atz_t = 0.0;
  for (int j = 0; j < n; ++j) {
    nx = std::max(nx, std::abs(D[j] * x[j]));
    nd = std::max(nd, std::abs(rx[j] * Di[j]));
    Px_t = std::max(Px_t, std::abs(Px[j] * Di[j]));
    Atz_t = std::max(Atz_t, std::abs(Atz[j] * Di[j]));
  }
  for (int i = 0; i < m; ++i) {
    ns = std::max(ns, std::abs(s[i] * Ei[i]));
    nz = std::max(nz, std::abs(E[i] * z[i]));
    np = std::max(np, std::abs(rz[i] * Ei[i]));
    Axs_t = std::max(Axs_t, std::abs((Ax[i] + s[i]) * Ei[i]));
  }
  met.pres_abs = np * it;
  met.dres_abs = nd * it / c;
  met.res_primal = met.pres_abs / std::max(1.0, eq.b_norm + nx * it + ns * it);
  met.res_dual = met.dres_abs / std::max(1.0, eq.q_norm + nx * it + nz * it / c);
  met.zt_norm = nz / c;
  met.Atz_t_norm = Atz_t / c;
  met.xt_norm = nx;
  met.Px_t_norm = Px_t / c;
  met.Axs_t_norm = Axs_t;
}

void Solver::Impl::compute_metrics() noexcept {
  compute_costs();
  compute_norms();
}

bool Solver::Impl::test_solved(double gap_abs, double gap_rel, double feas,
                               double ktratio) const noexcept {
  return met.res_primal <= feas && met.res_dual <= feas &&
         (met.gap_abs <= gap_abs || met.gap_rel <= gap_rel) && met.ktratio <= ktratio;
}

// z̃ certifies primal infeasibility when bᵀz̃ is clearly negative and Aᵀz̃ is small relative to
// it (docs/conic.md §Certificates).
bool Solver::Impl::test_primal_infeasible(double abs_tol, double rel_tol) const noexcept {
  return met.ktratio > 1.0 && met.bz_t < -abs_tol * std::max(met.zt_norm, 1e-300) &&
         met.Atz_t_norm <= -rel_tol * met.bz_t;
}

bool Solver::Impl::test_dual_infeasible(double abs_tol, double rel_tol) const noexcept {
  return met.ktratio > 1.0 && met.qx_t < -abs_tol * std::max(met.xt_norm, 1e-300) &&
         std::max(met.Px_t_norm, met.Axs_t_norm) <= -rel_tol * met.qx_t;
}

// Inconsistent equality rows (docs/conic.md §Certificates): the zero-cone rows of K̃ carry −ε,
// so their multipliers grow like (A x − b)/ε from the initial point on, the first directions
// are unusable and the iteration stops short. That z, restricted to those rows, is then a
// primal infeasibility certificate: Aᵀz̃ stays of the size of P x + q while bᵀz̃ grows like
// −‖A x − b‖²/ε. Tested with the same criteria as test_primal_infeasible (full, then reduced
// tolerances); on success z holds the certificate and met the values write_result needs.
Status Solver::Impl::equality_certificate() noexcept {
  bool any = false;
  for (int i = 0; i < m; ++i) t3[i] = 0.0;
  for (std::size_t c = 0; c < layout.cones.size(); ++c) {
    if (layout.cones[c].type != ConeType::Zero) continue;
    for (int i = layout.offsets[c]; i < layout.offsets[c] + layout.cones[c].dim; ++i) {
      t3[i] = z[i];
      any = any || z[i] != 0.0;
    }
  }
  if (!any) return Status::Unsolved;
  // Unscaled z̃ = Eẑ: bᵀz̃ = b̂ᵀẑ, Aᵀz̃ = D⁻¹Âᵀẑ (Â = EAD).
  const SparseMatrix& A = eq.As;
  double atz = 0.0, zn = 0.0, bz = 0.0;
  for (int j = 0; j < n; ++j) {
    double acc = 0.0;
    for (SparseMatrix::InnerIterator it(A, j); it; ++it) acc += it.value() * t3[it.row()];
    atz = std::max(atz, std::abs(acc * eq.Dinv[j]));
  }
  for (int i = 0; i < m; ++i) {
    bz += eq.bs[i] * t3[i];
    zn = std::max(zn, std::abs(eq.E[i] * t3[i]));
  }
  if (!std::isfinite(bz) || !std::isfinite(atz) || !std::isfinite(zn)) return Status::Unsolved;
  const Settings& st = settings;
  auto certifies = [&](double abs_tol, double rel_tol) {
    return bz < -abs_tol * zn && atz <= -rel_tol * bz;
  };
  Status status = Status::Unsolved;
  if (certifies(st.tol_infeas_abs, st.tol_infeas_rel)) {
    status = Status::PrimalInfeasible;
  } else if (certifies(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel)) {
    status = Status::AlmostPrimalInfeasible;
  }
  if (status != Status::Unsolved) {
    for (int i = 0; i < m; ++i) z[i] = t3[i];
    met.bz_t = bz / eq.cost_scale;
    met.zt_norm = zn / eq.cost_scale;
    met.Atz_t_norm = atz / eq.cost_scale;
  }
  return status;
}

// Clarabel's initial point: with H = I solve [P Aᵀ; A −I][x; z] = [−q; b], s = −z, then
// shift s and z into the cones; with P = 0 the primal and dual parts use separate solves.
bool Solver::Impl::initial_point() noexcept {
  cw.set_identity(layout);
  if (kkt->update_scaling(cw.view()) != KktStatus::Ok) return false;
  if (kkt->factor() != KktStatus::Ok) return false;
  if (has_P) {
    if (kkt->solve(cs(neg_q), cs(eq.bs), ms(x), ms(z)) != KktStatus::Ok) return false;
    for (int i = 0; i < m; ++i) s[i] = -z[i];
  } else {
    rhs_x.setZero();
    if (kkt->solve(cs(rhs_x), cs(eq.bs), ms(x), ms(t1)) != KktStatus::Ok) return false;
    for (int i = 0; i < m; ++i) s[i] = -t1[i];
    rhs_z.setZero();
    if (kkt->solve(cs(neg_q), cs(rhs_z), ms(v_n), ms(z)) != KktStatus::Ok) return false;
  }
  detail::shift_to_cone(layout, s.data(), true);
  detail::shift_to_cone(layout, z.data(), false);
  tau = 1.0;
  kappa = 1.0;
  return true;
}

// One Newton direction of the embedding (docs/conic.md §Newton step) from its solve on: with
// (x2, z2) the answer for [−η r_x; −η r_z + t2], t2 = W(λ \ d_s), and the constant solve
// (x1, z1), Δτ from the τ row, Δx = x2 + Δτ x1, Δz = z2 + Δτ z1, Δs = −t2 − H Δz,
// Δκ = −(d_κ + κ Δτ)/τ.
bool Solver::Impl::direction_finish(double eta_res, double d_kappa, double den, double& dtau,
                                    double& dkappa) noexcept {
  const double inv_tau = 1.0 / tau;
  const double num = -eta_res * rtau + d_kappa * inv_tau - dot(eq.qs.data(), x2.data(), n) -
                     2.0 * inv_tau * dot(Px.data(), x2.data(), n) - dot(eq.bs.data(), z2.data(), m);
  dtau = num / den;
  for (int j = 0; j < n; ++j) dx[j] = x2[j] + dtau * x1[j];
  for (int i = 0; i < m; ++i) dz[i] = z2[i] + dtau * z1[i];
  detail::neg_sum_H(layout, cw, t2.data(), dz.data(), ds.data());
  dkappa = -(d_kappa + kappa * dtau) * inv_tau;
  return std::isfinite(dtau) && std::isfinite(dkappa);
}

// Termination at the affine (predictor) step (docs/conic.md §Termination): the iterate moved by
// `step` along (dx, dz, ds, Δτ, Δκ) becomes the iterate, with its residuals and metrics, when it
// passes the Solved test; otherwise everything is as before the call. Swaps, no copies: the
// trial buffers trade places with the iterate's.
bool Solver::Impl::affine_step_solves(double step, double dtau, double dkappa) noexcept {
  for (int j = 0; j < n; ++j) x_t[j] = x[j] + step * dx[j];
  for (int i = 0; i < m; ++i) {
    z_t[i] = z[i] + step * dz[i];
    s_t[i] = s[i] + step * ds[i];
  }
  const auto swap_all = [&] {
    x.swap(x_t);
    z.swap(z_t);
    s.swap(s_t);
    Px.swap(Px_t);
    Atz.swap(Atz_t);
    Ax.swap(Ax_t);
    rx.swap(rx_t);
    rz.swap(rz_t);
  };
  swap_all();
  const double tau0 = tau, kappa0 = kappa, rtau0 = rtau, xPx0 = xPx, qx0 = qx_dot, bz0 = bz_dot;
  const Metrics met0 = met;
  tau += step * dtau;
  kappa += step * dkappa;
  compute_residuals();
  compute_metrics();
  const Settings& st = settings;
  if (test_solved(st.tol_gap_abs, st.tol_gap_rel, st.tol_feas, st.tol_ktratio)) return true;
  swap_all();
  tau = tau0;
  kappa = kappa0;
  rtau = rtau0;
  xPx = xPx0;
  qx_dot = qx0;
  bz_dot = bz0;
  met = met0;
  return false;
}

double Solver::Impl::step_length(double dtau, double dkappa) const noexcept {
  double a = 1e300;
  if (dtau < 0.0) a = std::min(a, -tau / dtau);
  if (dkappa < 0.0) a = std::min(a, -kappa / dkappa);
  return detail::step_length_pair(layout, s.data(), ds.data(), z.data(), dz.data(), a);
}

void Solver::Impl::write_result(Status status) noexcept {
  Result& r = result;
  r.status = status;
  const double c = eq.cost_scale;
  r.kappa_tau_ratio = kappa / tau;
  r.objective = met.pcost;
  r.dual_objective = met.dcost;
  r.primal_residual = met.pres_abs;
  r.dual_residual = met.dres_abs;
  r.gap = met.gap_abs;
  if (status == Status::PrimalInfeasible || status == Status::AlmostPrimalInfeasible) {
    // z certificate normalised to bᵀz = −1; x, s carry no meaning and are NaN.
    const double f = 1.0 / (-met.bz_t * c);
    for (int i = 0; i < m; ++i) r.z[i] = eq.E[i] * z[i] * f;
    r.x.setConstant(std::numeric_limits<double>::quiet_NaN());
    r.s.setConstant(std::numeric_limits<double>::quiet_NaN());
    r.objective = r.dual_objective = std::numeric_limits<double>::quiet_NaN();
  } else if (status == Status::DualInfeasible || status == Status::AlmostDualInfeasible) {
    // x certificate normalised to qᵀx = −1, s = −Ax scaled the same way; z is NaN.
    const double f = 1.0 / (-met.qx_t);
    for (int j = 0; j < n; ++j) r.x[j] = eq.D[j] * x[j] * f;
    for (int i = 0; i < m; ++i) r.s[i] = s[i] / eq.E[i] * f;
    r.z.setConstant(std::numeric_limits<double>::quiet_NaN());
    r.objective = r.dual_objective = std::numeric_limits<double>::quiet_NaN();
  } else {
    const double it = 1.0 / tau;
    for (int j = 0; j < n; ++j) r.x[j] = eq.D[j] * x[j] * it;
    for (int i = 0; i < m; ++i) {
      r.s[i] = s[i] / eq.E[i] * it;
      r.z[i] = eq.E[i] * z[i] * it / c;
    }
  }
}

void Solver::Impl::print_header() const {
  std::printf("hoclbf::conic  n = %d, m = %d, nnz(P) = %d, nnz(A) = %d, cones = %d, backend = %s\n",
              n, m, static_cast<int>(eq.Ps.nonZeros()), static_cast<int>(eq.As.nonZeros()),
              static_cast<int>(layout.cones.size()),
              kkt && kkt->kind() == Backend::Sparse ? "sparse" : "dense");
  std::printf("%4s %13s %13s %9s %9s %9s %9s %9s %8s\n", "iter", "pcost", "dcost", "gap", "pres",
              "dres", "k/t", "mu", "step");
}

void Solver::Impl::print_iteration(int iter, double mu, double step, bool predictor_only) const {
  if (iter == 0) {
    std::printf("%4d %13.6e %13.6e %9.2e %9.2e %9.2e %9.2e %9.2e %8s\n", iter, met.pcost, met.dcost,
                met.gap_abs, met.res_primal, met.res_dual, met.ktratio, mu, "---");
  } else {
    // "p": the step was the predictor's alone (termination at the affine step, run()).
    std::printf("%4d %13.6e %13.6e %9.2e %9.2e %9.2e %9.2e %9.2e %8.4f%s\n", iter, met.pcost,
                met.dcost, met.gap_abs, met.res_primal, met.res_dual, met.ktratio, mu, step,
                predictor_only ? "p" : "");
  }
}

const Result& Solver::Impl::run() noexcept {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const Settings& st = settings;
  result.backend_used = kkt->kind();
  result.message = {};
  auto finish = [&](Status status, std::string_view msg) -> const Result& {
    write_result(status);
    result.message = msg;
    result.solve_time_s = std::chrono::duration<double>(clock::now() - t0).count();
    if (st.verbose) {
      std::printf("status: %s (%.*s), iterations %d, time %.3e s\n",
                  std::string_view(to_string(status)).data(), static_cast<int>(msg.size()),
                  msg.data(), result.iterations, result.solve_time_s);
    }
    return result;
  };
  if (bad_P || bad_q || bad_A || bad_b) {
    result.status = Status::InvalidData;
    result.message = bad_message;
    result.iterations = 0;
    result.solve_time_s = 0.0;
    return result;
  }
  if (data_changed) {
    eq.compute(prob, layout, st);
    for (int j = 0; j < n; ++j) neg_q[j] = -eq.qs[j];  // the constant solve's [−q; b]
    has_P = false;
    for (int k = 0; k < eq.Ps.nonZeros(); ++k)
      if (eq.Ps.valuePtr()[k] != 0.0) has_P = true;
    kkt->update_values();
    data_changed = false;
  }
  result.iterations = 0;
  if (st.verbose) print_header();
  kkt->set_refinement_floor(0.0);  // the initial point is solved to full accuracy
  if (!initial_point()) {
    compute_residuals();
    compute_metrics();
    return finish(Status::NumericalError, "KKT factorisation failed at the initial point");
  }

  double mu = 0.0, step = 0.0, last_rel_dtau = 0.0;
  bool norms_current = false;
  enum class Stop { None, MaxIter, Time, Numerical, Progress } stop = Stop::None;
  for (int iter = 0;; ++iter) {
    result.iterations = iter;
    compute_residuals();
    compute_costs();
    // test_solved needs the gap within tolerance and the infeasibility tests need κ/τ > 1:
    // otherwise no test can pass and the norms wait (they are ~4 % of a control step).
    norms_current = st.verbose || !(met.ktratio <= 1.0) || !(met.gap_abs > st.tol_gap_abs) ||
                    !(met.gap_rel > st.tol_gap_rel);
    if (norms_current) compute_norms();
    mu = (dot(s.data(), z.data(), m) + tau * kappa) / (degree + 1);
    if (st.verbose) print_iteration(iter, mu, step);
    if (!std::isfinite(met.pcost) || !std::isfinite(met.dcost) || !std::isfinite(mu)) {
      stop = Stop::Numerical;
      break;
    }
    if (test_solved(st.tol_gap_abs, st.tol_gap_rel, st.tol_feas, st.tol_ktratio))
      return finish(Status::Solved, {});
    if (test_primal_infeasible(st.tol_infeas_abs, st.tol_infeas_rel))
      return finish(Status::PrimalInfeasible, {});
    if (test_dual_infeasible(st.tol_infeas_abs, st.tol_infeas_rel))
      return finish(Status::DualInfeasible, {});
    if (stop != Stop::None) break;
    if (iter >= st.max_iter) {
      stop = Stop::MaxIter;
      break;
    }
    // No clock read per iteration without a limit (the default): one costs about 1 % of a
    // control-step solve.
    if (std::isfinite(st.time_limit_s) &&
        std::chrono::duration<double>(clock::now() - t0).count() > st.time_limit_s) {
      stop = Stop::Time;
      break;
    }

    // Inexact Newton (docs/conic.md §KKT backends): this iteration's directions need an error
    // well below μ, the scale of their complementarity targets, not 1e-12.
    const double refinement_floor = st.iterative_refinement_mu_fraction * mu;
    kkt->set_refinement_floor(refinement_floor);
    // The constant solve's error reaches the directions multiplied by Δτ (Δx = x2 + Δτ·x1), so
    // it may be refined to floor·τ/|Δτ| (docs/conic.md §KKT backends). Δτ is known only after
    // the solves: the scale is guessed from the last iteration's Δτ with a safety factor, and
    // checked against this iteration's (constant_solve_too_loose below).
    double const_scale = 1.0;
    if (refinement_floor > 0.0 && last_rel_dtau > 0.0)
      const_scale = std::max(
          1.0, std::min(kMaxConstantFloorScale, 1.0 / (kConstantFloorSafety * last_rel_dtau)));
    kkt->set_first_floor_scale(const_scale);
    // Scaling and factorisation; then, in one paired sweep, the constant solve
    // K [x1; z1] = [−q; b] and the affine (predictor) solve (d_s = λ∘λ, d_κ = κτ, η = 1).
    if (!detail::update_scaling(layout, s.data(), z.data(), cw) ||
        kkt->update_scaling(cw.view()) != KktStatus::Ok || kkt->factor() != KktStatus::Ok) {
      stop = Stop::Numerical;
      break;
    }
    detail::jordan_prod(layout, cw.lambda.data(), cw.lambda.data(), d_s.data());
    // The predictor's W(λ \ (λ∘λ)) is Wλ = s (NT scaling: λ = Wz = W⁻¹s), so its right-hand
    // side needs neither the Jordan division nor the product with W (docs/conic.md §Newton step).
    for (int i = 0; i < m; ++i) t2[i] = s[i];
    for (int j = 0; j < n; ++j) rhs_x[j] = -rx[j];
    for (int i = 0; i < m; ++i) rhs_z[i] = -rz[i] + s[i];
    if (kkt->solve2(cs(neg_q), cs(eq.bs), ms(x1), ms(z1), cs(rhs_x), cs(rhs_z), ms(x2), ms(z2)) !=
        KktStatus::Ok) {
      stop = Stop::Numerical;
      break;
    }
    // den = −[(x1 − x/τ)ᵀP(x1 − x/τ) + z1ᵀHz1 + κ/τ] < 0: the τ-row pivot, formed as a sum of
    // nonnegative terms so that it keeps its sign in floating point.
    const auto tau_pivot = [&] {
      for (int j = 0; j < n; ++j) v_n[j] = x1[j] - x[j] / tau;
      sym_mul(eq, v_n.data(), Pv_n.data());
      return -(std::max(0.0, dot(v_n.data(), Pv_n.data(), n)) +
               std::max(0.0, detail::quad_H(layout, cw, z1.data())) + kappa / tau);
    };
    double den = tau_pivot();
    // A Δτ larger than the guess: the constant solve again at the plain floor, and the
    // direction finished with it (control step: in 2,402 of 92,270 iterations).
    const auto constant_solve_too_loose = [&](double dt) {
      return const_scale > 1.0 && const_scale * std::abs(dt) > tau;
    };
    const auto resolve_constant = [&] {
      const_scale = 1.0;
      if (kkt->solve(cs(neg_q), cs(eq.bs), ms(x1), ms(z1)) != KktStatus::Ok) return false;
      den = tau_pivot();
      return true;
    };

    // Affine (predictor) direction.
    double dtau_a = 0.0, dkappa_a = 0.0;
    if (!direction_finish(1.0, kappa * tau, den, dtau_a, dkappa_a)) {
      stop = Stop::Numerical;
      break;
    }
    if (constant_solve_too_loose(dtau_a) &&
        (!resolve_constant() || !direction_finish(1.0, kappa * tau, den, dtau_a, dkappa_a))) {
      stop = Stop::Numerical;
      break;
    }
    const double alpha_aff = std::min(1.0, step_length(dtau_a, dkappa_a));
    // Near the end the predictor step alone usually lands inside every tolerance (control step:
    // 7,388 of 10,000 solves end there, 97 % of the trials pass): when it would bring the gap
    // within tolerance — the gap shrinks about like 1 − step — the stopping tests run at that
    // point, and a pass ends the solve without the corrector, a third of an iteration.
    const double step_aff = st.max_step_fraction * alpha_aff;
    if (((1.0 - step_aff) * met.gap_abs <= st.tol_gap_abs ||
         (1.0 - step_aff) * met.gap_rel <= st.tol_gap_rel) &&
        affine_step_solves(step_aff, dtau_a, dkappa_a)) {
      result.iterations = iter + 1;
      if (st.verbose) {
        mu = (dot(s.data(), z.data(), m) + tau * kappa) / (degree + 1);
        print_iteration(iter + 1, mu, step_aff, true);
      }
      return finish(Status::Solved, {});
    }
    const double sigma = std::pow(1.0 - alpha_aff, 3);
    dx_a.swap(dx);
    dz_a.swap(dz);
    ds_a.swap(ds);

    // Combined (corrector) direction: d_s = λ∘λ + (W⁻¹Δs_a)∘(WΔz_a) − σμe (d_s holds λ∘λ from
    // the predictor), d_κ = κτ + Δκ_aΔτ_a − σμ, η = 1 − σ; right-hand side
    // [−ηr_x; −ηr_z + W(λ \ d_s)], t2 = W(λ \ d_s) kept for direction_finish. The cone part is
    // one pass over the blocks (corrector_rhs).
    const double eta_c = 1.0 - sigma;
    detail::corrector_rhs(layout, cw, ds_a.data(), dz_a.data(), -sigma * mu, eta_c, rz.data(),
                          d_s.data(), t1.data(), t2.data(), t3.data(), rhs_z.data());
    for (int j = 0; j < n; ++j) rhs_x[j] = -eta_c * rx[j];
    double dtau = 0.0, dkappa = 0.0;
    const double d_kappa_c = kappa * tau + dkappa_a * dtau_a - sigma * mu;
    if (kkt->solve(cs(rhs_x), cs(rhs_z), ms(x2), ms(z2)) != KktStatus::Ok ||
        !direction_finish(eta_c, d_kappa_c, den, dtau, dkappa)) {
      stop = Stop::Numerical;
      break;
    }
    if (constant_solve_too_loose(dtau) &&
        (!resolve_constant() || !direction_finish(1.0 - sigma, d_kappa_c, den, dtau, dkappa))) {
      stop = Stop::Numerical;
      break;
    }
    last_rel_dtau = std::abs(dtau) / tau;
    step = st.max_step_fraction * std::min(1.0, step_length(dtau, dkappa));
    if (step < st.min_terminate_step_length) {
      stop = Stop::Progress;
      break;
    }
    for (int j = 0; j < n; ++j) x[j] += step * dx[j];
    for (int i = 0; i < m; ++i) {
      z[i] += step * dz[i];
      s[i] += step * ds[i];
    }
    tau += step * dtau;
    kappa += step * dkappa;
  }

  // Reduced-accuracy fallbacks at the last iterate.
  if (!norms_current) compute_norms();
  if (std::isfinite(met.pcost) && std::isfinite(met.dcost)) {
    if (test_solved(st.reduced_tol_gap_abs, st.reduced_tol_gap_rel, st.reduced_tol_feas,
                    st.reduced_tol_ktratio))
      return finish(Status::AlmostSolved, "reduced accuracy");
    if (test_primal_infeasible(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel))
      return finish(Status::AlmostPrimalInfeasible, "reduced accuracy");
    if (test_dual_infeasible(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel))
      return finish(Status::AlmostDualInfeasible, "reduced accuracy");
  }
  if (stop == Stop::Progress || stop == Stop::Numerical) {
    const Status cert = equality_certificate();
    if (cert != Status::Unsolved)
      return finish(cert, "the equality (zero-cone) rows are inconsistent; z on them certifies it");
  }
  switch (stop) {
    case Stop::MaxIter:
      return finish(Status::MaxIterations, "iteration limit reached");
    case Stop::Time:
      return finish(Status::TimeLimit, "time limit reached");
    case Stop::Progress:
      return finish(Status::NumericalError, "insufficient progress (step too short)");
    default:
      return finish(Status::NumericalError, "KKT factorisation or solve failed");
  }
}

// ---------------------------------------------------------------------------------------------

Solver::Solver() : impl_(std::make_unique<Impl>()) {}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

void Solver::setup(const Problem& problem, const Settings& settings) {
  validate(problem);
  validate(settings);
  auto impl = std::make_unique<Impl>();
  Impl& d = *impl;
  d.prob = problem;
  d.prob.P.makeCompressed();
  d.prob.A.makeCompressed();
  d.settings = settings;
  d.n = static_cast<int>(problem.q.size());
  d.m = static_cast<int>(problem.b.size());

  d.layout = detail::make_cone_layout(problem.cones);
  const ConeLayout& L = d.layout;
  d.degree = detail::cone_degree(L);
  d.eq.setup(d.prob, L);
  d.allocate();

  d.kkt = detail::make_kkt_solver(settings.backend, d.n, d.m, settings.dense_max_size);
  if (!d.kkt)
    throw InvalidProblem(
        "Settings.backend = sparse: no sparse KKT backend is compiled into this build");
  // Automatic (negative) settings resolved for the backend (measurements: docs/conic.md).
  const bool dense = d.kkt->kind() == Backend::Dense;
  if (d.settings.equilibrate_tolerance < 0.0)
    d.settings.equilibrate_tolerance = dense ? kDenseEquilibrateTolerance : 0.0;
  if (d.settings.iterative_refinement_mu_fraction < 0.0)
    d.settings.iterative_refinement_mu_fraction = dense ? kDenseRefinementMuFraction : 0.0;
  detail::KktSettings ks;
  ks.static_regularization = settings.static_regularization;
  ks.static_regularization_constant = settings.static_regularization_constant;
  ks.static_regularization_proportional = settings.static_regularization_proportional;
  ks.dynamic_regularization = settings.dynamic_regularization;
  ks.dynamic_regularization_eps = settings.dynamic_regularization_eps;
  ks.dynamic_regularization_delta = settings.dynamic_regularization_delta;
  ks.iterative_refinement = settings.iterative_refinement;
  ks.iterative_refinement_reltol = settings.iterative_refinement_reltol;
  ks.iterative_refinement_abstol = settings.iterative_refinement_abstol;
  ks.iterative_refinement_max_iter = settings.iterative_refinement_max_iter;
  ks.iterative_refinement_stop_ratio = settings.iterative_refinement_stop_ratio;
  if (d.kkt->setup(d.eq.Ps, d.eq.As, d.layout, ks) != KktStatus::Ok)
    throw InvalidProblem("Settings.backend: the KKT backend rejected the problem at setup");
  d.is_setup = true;
  d.data_changed = true;
  impl_ = std::move(impl);
}

namespace {
bool all_finite(std::span<const double> v) noexcept {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
}  // namespace

bool Solver::update_P(std::span<const double> v) noexcept {
  if (!impl_ || !impl_->is_setup) return false;
  Impl& d = *impl_;
  if (static_cast<long>(v.size()) != d.prob.P.nonZeros()) {
    d.bad_P = true;
    d.bad_message = "update_P: wrong number of values (must equal nnz of P's upper triangle)";
    return false;
  }
  if (!all_finite(v)) {
    d.bad_P = true;
    d.bad_message = "update_P: a value is NaN or Inf";
    return false;
  }
  std::copy(v.begin(), v.end(), d.prob.P.valuePtr());
  d.bad_P = false;
  d.data_changed = true;
  return true;
}

bool Solver::update_q(std::span<const double> v) noexcept {
  if (!impl_ || !impl_->is_setup) return false;
  Impl& d = *impl_;
  if (static_cast<long>(v.size()) != d.n) {
    d.bad_q = true;
    d.bad_message = "update_q: wrong number of values (must equal n)";
    return false;
  }
  if (!all_finite(v)) {
    d.bad_q = true;
    d.bad_message = "update_q: a value is NaN or Inf";
    return false;
  }
  std::copy(v.begin(), v.end(), d.prob.q.data());
  d.bad_q = false;
  d.data_changed = true;
  return true;
}

bool Solver::update_A(std::span<const double> v) noexcept {
  if (!impl_ || !impl_->is_setup) return false;
  Impl& d = *impl_;
  if (static_cast<long>(v.size()) != d.prob.A.nonZeros()) {
    d.bad_A = true;
    d.bad_message = "update_A: wrong number of values (must equal nnz of A)";
    return false;
  }
  if (!all_finite(v)) {
    d.bad_A = true;
    d.bad_message = "update_A: a value is NaN or Inf";
    return false;
  }
  std::copy(v.begin(), v.end(), d.prob.A.valuePtr());
  d.bad_A = false;
  d.data_changed = true;
  return true;
}

bool Solver::update_b(std::span<const double> v) noexcept {
  if (!impl_ || !impl_->is_setup) return false;
  Impl& d = *impl_;
  if (static_cast<long>(v.size()) != d.m) {
    d.bad_b = true;
    d.bad_message = "update_b: wrong number of values (must equal m)";
    return false;
  }
  if (!all_finite(v)) {
    d.bad_b = true;
    d.bad_message = "update_b: a value is NaN or Inf";
    return false;
  }
  std::copy(v.begin(), v.end(), d.prob.b.data());
  d.bad_b = false;
  d.data_changed = true;
  return true;
}

const Result& Solver::solve() noexcept {
  static Result moved_from = [] {
    Result r;
    r.status = Status::InvalidData;
    r.message = "solve() called on a moved-from Solver";
    return r;
  }();
  if (!impl_) return moved_from;
  Impl& d = *impl_;
  if (!d.is_setup) {
    d.result.status = Status::InvalidData;
    d.result.message = "solve() called before setup()";
    return d.result;
  }
  return d.run();
}

const Result& Solver::result() const noexcept {
  static const Result empty{};
  return impl_ ? impl_->result : empty;
}
const Problem& Solver::problem() const noexcept {
  return impl_->prob;
}
const Settings& Solver::settings() const noexcept {
  return impl_->settings;
}
bool Solver::is_setup() const noexcept {
  return impl_ && impl_->is_setup;
}

}  // namespace hoclbf::conic
