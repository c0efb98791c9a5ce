// Termination of the interior-point method (docs/conic.md §Termination, §Certificates): the
// unscaled metrics of the iterate, the stopping tests, the certificate of inconsistent equality
// rows, and the Result written from the final iterate. Status names for JSON and logs.
#include <algorithm>
#include <cmath>
#include <limits>

#include "solver_impl.hpp"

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
  return certify_zero_rows();
}

// The candidate ẑ in t3 (scaled, zero off the zero-cone rows) tested as a primal infeasibility
// certificate with the criteria of test_primal_infeasible (full, then reduced tolerances); on
// success z holds it and met the values write_result needs.
Status Solver::Impl::certify_zero_rows() noexcept {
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

}  // namespace hoclbf::conic
