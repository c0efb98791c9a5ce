// The SCvx iteration (docs/scvx.md §3, §3.1): solve the SOCP about the reference, measure
// the step, and accept it (Penalty: always) or shrink the trust region (Adaptive,
// AdaptiveRadius: the ρ test of the predicted against the actual decrease).
#include <algorithm>
#include <cmath>
#include <limits>

#include "solver_impl.hpp"

namespace hoclbf::scvx {

using detail::Clock;
using detail::seconds_since;

// A predicted merit change within this multiple of the SOCP's relative gap tolerance is
// round-off: the polish has reached the subproblem's accuracy.
constexpr double kStallFactor = 10.0;

// The original objective of the SOCP without penalties (docs/scvx.md §3), with the
// roll-torque effort term.
double Solver::Impl::objective(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                               double sigma) const {
  const double phi = settings.objective == Objective::MinimumTime
                         ? settings.w_time * sigma
                         : -settings.w_fuel * X(models::Rocket6DoF::kMass, K - 1);
  return phi + roll_weight * U.row(models::Rocket6DoF::kRollTorque).squaredNorm();
}

// Σ_k ‖S⁻¹(x_{k+1} − F(x_k, u_k, u_{k+1}, σ))‖₁: the nonlinear counterpart of the scaled
// ‖ν‖₁ (Mao, Szmuk & Açıkmeşe 2016: the virtual control is the linearised defect). The other
// constraints need no penalty: the convex ones hold exactly, and ûᵀT ≥ T_min implies
// ‖T‖ ≥ T_min. +∞ on a non-finite value. Allocation-free.
double Solver::Impl::nonlinear_penalty(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                                       double sigma, double& defect_inf) noexcept {
  double sum = 0.0;
  defect_inf = 0.0;
  for (int k = 0; k + 1 < K; ++k) {
    const StateVector d = X.col(k + 1) - disc->propagate(X.col(k), U.col(k), U.col(k + 1), sigma);
    sum += d.cwiseAbs().dot(inv_scale.head<kNx>());
    defect_inf = std::max(defect_inf, d.lpNorm<Eigen::Infinity>());
  }
  if (!std::isfinite(sum)) defect_inf = sum = std::numeric_limits<double>::infinity();
  return sum;
}

void Solver::Impl::extract(const Eigen::VectorXd& z, double& nu1, double& trust,
                           double& sigma_new) {
  trust = 0.0;
  for (int k = 0; k < K; ++k) {
    X_new.col(k) = z.segment<kNx>(ix(k));
    U_new.col(k) = z.segment<kNu>(iu(k));
    trust += (X_new.col(k) - X_ref.col(k)).cwiseAbs2().dot(inv_scale2.head<kNx>()) +
             (U_new.col(k) - U_ref.col(k)).cwiseAbs2().dot(inv_scale2.tail<kNu>());
  }
  sigma_new = z(isigma());
  nu1 = 0.0;
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < kNx; ++i) {
      const double nu = z(inup(k) + i) - z(inum(k) + i);
      result.nu(i, k) = nu;
      nu1 += std::abs(nu) * inv_scale(i);
    }
}

const Result& Solver::Impl::run(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0,
                                double sigma0) noexcept {
  Result& r = result;
  const auto t_start = Clock::now();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.status = Status::Unsolved;
  r.iterations = 0;
  r.rejected_steps = 0;
  r.history.clear();
  r.discretisation_time_s = 0.0;
  r.socp_time_s = 0.0;
  r.nu_norm1 = r.trust_sum = r.defect = nan;  // no iterate yet
  r.path_check = PathCheck{};
  r.path_rounds = r.polish_iterations = 0;
  r.last_socp_status = conic::Status::Unsolved;
  if (X0.rows() != kNx || X0.cols() != K || U0.rows() != kNu || U0.cols() != K || !X0.allFinite() ||
      !U0.allFinite() || !(sigma0 > 0.0)) {
    r.status = Status::DiscretisationFailed;
    r.total_time_s = seconds_since(t_start);
    return r;
  }
  if (&X0 != &X_ref) X_ref = X0;
  if (&U0 != &U_ref) U_ref = U0;
  sigma_ref = sigma0;
  radius = settings.tr_radius0;
  const double m0 = problem.x_initial(models::Rocket6DoF::kMass);
  const auto physical_cost = [&](const Eigen::MatrixXd& X, double sigma) {
    return settings.objective == Objective::MinimumTime ? sigma : m0 - X(0, K - 1);
  };
  // The reference's discretisation stays valid after a rejected step (Adaptive): the same
  // reference is re-solved with a smaller radius, without integrating it again.
  bool discretised = false;
  double J_ref = 0.0;  // penalised nonlinear cost of the reference (Adaptive)
  // The ρ rule starts once an iterate is dynamically feasible (‖ν‖₁ < nu_tol): before, the
  // merit is dominated by w_virtual × the defect of the straight-line guess and the rule
  // shrinks the region until progress stalls (docs/scvx.md §3.1), so those steps are all
  // taken with the initial radius, as Penalty does.
  bool rho_rule = false;
  if (al) run_augmented_lagrangian(r, nan);
  for (int it = 1; !al && it <= settings.max_iterations; ++it) {
    IterationInfo info;
    info.iteration = it;
    auto t0 = Clock::now();
    if (!discretised) {
      if (!std::isfinite(discretise_reference(info, r, t0))) break;
      if (adaptive) {
        // J(x̄) from the propagation compute() has just done (same RK4 grid as propagate).
        double pen = 0.0;
        for (int k = 0; k + 1 < K; ++k)
          pen += (X_ref.col(k + 1) - disc->propagated(k)).cwiseAbs().dot(inv_scale.head<kNx>());
        J_ref = objective(X_ref, U_ref, sigma_ref) + settings.w_virtual * pen;
      }
      discretised = adaptive;  // Penalty: every iteration moves the reference
    }
    write_trust_region();
    if (adaptive) info.trust_radius = radius;
    if (adaptive && !hard) socp_solver.update_P(P_values);
    info.discretisation_time_s = seconds_since(t0);
    r.discretisation_time_s += info.discretisation_time_s;
    socp_solver.update_b(b_values);
    socp_solver.update_q(q_values);
    t0 = Clock::now();
    const conic::Result& sr = socp_solver.solve();
    info.socp_time_s = seconds_since(t0);
    r.socp_time_s += info.socp_time_s;
    info.socp_status = sr.status;
    info.socp_iterations = sr.iterations;
    r.last_socp_status = sr.status;
    r.iterations = it;
    if (!conic::is_solved(sr.status)) {
      // No new iterate: its numbers are undefined (null in JSON); the previous one is kept.
      info.cost = info.socp_objective = info.nu_norm1 = info.trust_sum = nan;
      info.sigma = info.delta_sigma = info.defect = nan;
      info.accepted = false;
      r.status = Status::SocpFailed;
      r.history.push_back(info);
      if (callback) callback(info);
      break;
    }
    double nu1 = 0.0, trust = 0.0, sigma_new = 0.0;
    extract(sr.x, nu1, trust, sigma_new);
    info.nu_norm1 = nu1;
    info.trust_sum = trust;
    info.sigma = sigma_new;
    info.delta_sigma = sigma_new - sigma_ref;
    info.socp_objective = sr.objective;
    info.cost = physical_cost(X_new, sigma_new);
    t0 = Clock::now();
    bool converged = false;
    if (!adaptive) {
      X_ref.swap(X_new);
      U_ref.swap(U_new);
      sigma_ref = sigma_new;
      info.defect = disc->defect(X_ref, U_ref, sigma_ref);
      converged = nu1 < settings.nu_tol && trust < settings.delta_tol;
    } else {
      // SCvx trust-region update (docs/scvx.md §3.1): ρ = ΔJ/ΔL with ΔL = J(x̄) − L(x) the
      // decrease the convex model predicts and ΔJ = J(x̄) − J(x) the one the nonlinear
      // dynamics deliver.
      double defect_inf = 0.0;
      const double pen = nonlinear_penalty(X_new, U_new, sigma_new, defect_inf);
      const double phi = objective(X_new, U_new, sigma_new);
      const double dL = J_ref - (phi + settings.w_virtual * nu1);
      const double dJ = J_ref - (phi + settings.w_virtual * pen);
      info.defect = defect_inf;
      info.predicted_decrease = dL;
      info.actual_decrease = dJ;
      // ΔL ≤ 0: the model sees no descent (only possible at a stationary reference or from
      // round-off); the step is not trusted.
      const double rho = dL > 0.0 ? dJ / dL : -std::numeric_limits<double>::infinity();
      info.rho = rho;
      // Stop on a small predicted decrease (SCpp's change_threshold) or a small step (the
      // Penalty criterion; SCPToolbox's ε_abs) — the first alone waits for w_virtual × the
      // remaining defect to fall below cost_tol.
      converged = rho_rule && nu1 < settings.nu_tol && std::isfinite(pen) &&
                  (dL < settings.cost_tol || trust < settings.delta_tol);
      info.accepted = !rho_rule || converged || (std::isfinite(dJ) && rho >= settings.rho0);
      if (!rho_rule) {
        rho_rule = nu1 < settings.nu_tol;
      } else if (!converged) {
        if (!info.accepted || rho < settings.rho1)
          radius = std::max(settings.tr_radius_min, radius / settings.tr_shrink);
        else if (rho >= settings.rho2)
          radius = std::min(settings.tr_radius_max, radius * settings.tr_grow);
      }
      if (info.accepted) {
        X_ref.swap(X_new);
        U_ref.swap(U_new);
        sigma_ref = sigma_new;
        discretised = false;
      } else {
        ++r.rejected_steps;
      }
    }
    const double t_def = seconds_since(t0);
    info.discretisation_time_s += t_def;
    r.discretisation_time_s += t_def;
    if (info.accepted) {
      r.nu_norm1 = nu1;
      r.trust_sum = trust;
      r.defect = info.defect;
    }
    r.history.push_back(info);
    if (callback) callback(info);
    if (converged) {
      r.status = Status::Converged;
      break;
    }
  }
  if (r.status == Status::Unsolved) r.status = Status::MaxIterations;
  for (int k = 0; k < K; ++k) r.X.col(k) = from_frame(settings.velocity_frame, X_ref.col(k));
  r.U = U_ref;
  r.sigma = sigma_ref;
  r.total_time_s = seconds_since(t_start);
  return r;
}

double Solver::Impl::al_merit(double f, const Eigen::MatrixXd& g) const noexcept {
  return f + (lambda.array() * g.array()).sum() + 0.5 * al_w * g.squaredNorm();
}

double Solver::Impl::candidate_defects(double& defect_inf) noexcept {
  const double sigma = z_sigma;
  double sum = 0.0;
  defect_inf = 0.0;
  for (int k = 0; k + 1 < K; ++k) {
    const StateVector d =
        X_new.col(k + 1) -
        (accurate ? accurate_flow(k, X_new.col(k), U_new.col(k), U_new.col(k + 1), sigma)
                  : disc->propagate(X_new.col(k), U_new.col(k), U_new.col(k + 1), sigma));
    g_new.col(k) = d.cwiseProduct(inv_scale.head<kNx>());
    sum += g_new.col(k).lpNorm<1>();
    defect_inf = std::max(defect_inf, d.lpNorm<Eigen::Infinity>());
  }
  if (!std::isfinite(sum)) defect_inf = sum = std::numeric_limits<double>::infinity();
  return sum;
}

// SCvx* (Oguri 2023; docs/scvx.md §3.2). Per iteration: discretise about the reference
// (skipped after a rejected step), solve the SOCP with the hard radius r and the augmented
// Lagrangian price of ν, then
//   J = f + λᵀg + (w/2)‖g‖² (nonlinear defects g), L = f + λᵀν + (w/2)‖ν‖² (SOCP),
//   ΔJ = J(x̄) − J(x), ΔL = J(x̄) − L(x), ρ = ΔJ/ΔL;
//   stop when |ΔJ| ≤ opt_tol·max(1, |f(x̄)|) and ‖g(x)‖₁ ≤ feas_tol;
//   ρ ≥ ρ₀: accept, and when |ΔJ| < δ or the step is stationary (|ΔJ| within opt_tol) but not
//   feasible: λ ← λ + w g, w ← min(β w, w_max), δ ← γ δ (δ = |ΔJ| the first time);
//   radius: ρ < ρ₁ shrink, ρ ≥ ρ₂ grow (rejected: shrink).
// An SOCP that ends without a solution for a numerical reason counts as a rejected step
// (the radius shrinks); an infeasibility certificate, or a numerical failure at r_min, ends
// the run with SocpFailed.
double Solver::Impl::discretise_reference(IterationInfo& info, Result& r,
                                          Clock::time_point t0) noexcept {
  double defect = disc->compute(X_ref, U_ref, sigma_ref);
  if (accurate && std::isfinite(defect))
    for (int k = 0; k + 1 < K; ++k) {
      flow_corr.col(k) = accurate_flow(k, X_ref.col(k), U_ref.col(k), U_ref.col(k + 1), sigma_ref) -
                         disc->propagated(k);
      if (!flow_corr.col(k).allFinite()) defect = std::numeric_limits<double>::infinity();
    }
  if (!std::isfinite(defect)) {
    info.discretisation_time_s = seconds_since(t0);
    r.discretisation_time_s += info.discretisation_time_s;
    r.status = Status::DiscretisationFailed;
    return defect;
  }
  write_iteration_data();
  socp_solver.update_A(A_values);
  return defect;
}

bool Solver::Impl::al_loop(Result& r, double nan, int max_it, double feas_tol, bool restore,
                           bool& stalled) noexcept {
  stalled = false;
  bool discretised = false;
  double f_ref = 0.0, J_ref = 0.0;
  double delta = std::numeric_limits<double>::infinity();
  const double m0 = problem.x_initial(models::Rocket6DoF::kMass);
  for (int n = 0; n < max_it; ++n) {
    const int it = r.iterations + 1;
    IterationInfo info;
    info.iteration = it;
    auto t0 = Clock::now();
    if (!discretised) {
      double ref_defect = discretise_reference(info, r, t0);
      if (!std::isfinite(ref_defect)) return false;
      if (accurate) ref_defect = 0.0;
      for (int k = 0; k + 1 < K; ++k) {
        const StateVector d = X_ref.col(k + 1) - disc->propagated(k) - flow_corr.col(k);
        g_ref.col(k) = d.cwiseProduct(inv_scale.head<kNx>());
        if (accurate) ref_defect = std::max(ref_defect, d.lpNorm<Eigen::Infinity>());
      }
      f_ref = objective(X_ref, U_ref, sigma_ref);
      r.defect = ref_defect;  // of the iterate that would be returned now
      discretised = true;
    }
    J_ref = al_merit(f_ref, g_ref);
    info.trust_radius = radius;
    info.penalty_weight = al_w;
    info.multiplier_norm = lambda.lpNorm<Eigen::Infinity>();
    write_trust_region();
    socp_solver.update_P(P_values);
    socp_solver.update_b(b_values);
    socp_solver.update_q(q_values);
    info.discretisation_time_s = seconds_since(t0);
    r.discretisation_time_s += info.discretisation_time_s;
    t0 = Clock::now();
    const conic::Result& sr = socp_solver.solve();
    info.socp_time_s = seconds_since(t0);
    r.socp_time_s += info.socp_time_s;
    info.socp_status = sr.status;
    info.socp_iterations = sr.iterations;
    r.last_socp_status = sr.status;
    r.iterations = it;
    if (!conic::is_solved(sr.status)) {
      info.cost = info.socp_objective = info.nu_norm1 = info.trust_sum = nan;
      info.sigma = info.delta_sigma = info.defect = nan;
      info.accepted = false;
      ++r.rejected_steps;
      r.history.push_back(info);
      if (callback) callback(info);
      // The convex constraints do not depend on r once the reference satisfies them: an
      // infeasibility certificate is final, so is a numerical failure at the smallest radius.
      if (conic::is_infeasible(sr.status) || radius <= settings.tr_radius_min) {
        r.status = Status::SocpFailed;
        return false;
      }
      radius = std::max(settings.tr_radius_min, radius / settings.tr_shrink);
      continue;
    }
    double nu1 = 0.0, trust = 0.0;
    extract(sr.x, nu1, trust, z_sigma);
    const double sigma_new = z_sigma;
    info.nu_norm1 = nu1;
    info.trust_sum = trust;
    info.sigma = sigma_new;
    info.delta_sigma = sigma_new - sigma_ref;
    info.socp_objective = sr.objective;
    info.cost = settings.objective == Objective::MinimumTime ? sigma_new : m0 - X_new(0, K - 1);
    t0 = Clock::now();
    double defect_inf = 0.0;
    const double chi = candidate_defects(defect_inf);
    const double f_new = objective(X_new, U_new, sigma_new);
    // L(x) from the SOCP's own ν (extract wrote it, unscaled, into result.nu).
    double L_pen = 0.0;
    for (int k = 0; k + 1 < K; ++k)
      for (int i = 0; i < kNx; ++i) {
        const double nu = result.nu(i, k) * inv_scale(i);
        L_pen += lambda(i, k) * nu + 0.5 * al_w * nu * nu;
      }
    const double J_new = std::isfinite(chi) ? al_merit(f_new, g_new) : chi;
    const double dJ = J_ref - J_new;
    const double dL = J_ref - (f_new + L_pen);
    const double rho = dL > 0.0 ? dJ / dL : -std::numeric_limits<double>::infinity();
    info.defect = defect_inf;
    info.predicted_decrease = dL;
    info.actual_decrease = dJ;
    info.rho = rho;
    const bool stationary =
        std::isfinite(chi) && std::abs(dJ) <= settings.opt_tol * std::max(1.0, std::abs(f_ref));
    // Polish: also done when stationary and the re-integration already meets terminal_tol
    // (a flat objective, as minimum fuel, keeps creeping and re-creating a defect of the
    // order of its steps that a small miss does not need removed).
    bool converged = !restore && stationary && chi <= feas_tol;
    if (accurate && !restore && stationary && !converged) {
      PathCheck& c = r.path_check;
      converged = checker->run(U_new, sigma_new, c) &&
                  c.terminal.position <= settings.terminal_tol &&
                  c.terminal.velocity <= settings.terminal_tol;
    }
    info.accepted = converged || (std::isfinite(dJ) && (restore || rho >= settings.rho0));
    restore = false;
    if (info.accepted) {
      X_ref.swap(X_new);
      U_ref.swap(U_new);
      sigma_ref = sigma_new;
      g_ref.swap(g_new);
      f_ref = f_new;
      discretised = false;
      r.nu_norm1 = nu1;
      r.trust_sum = trust;
      r.defect = defect_inf;
      // Also at a stationary point of the penalised problem that is not yet feasible: δ has
      // fallen below what the steps still change, and only new multipliers move the defect.
      if (!converged && (std::abs(dJ) < delta || stationary)) {
        lambda += al_w * g_ref;
        al_w = std::min(settings.al_w_max, settings.al_beta * al_w);
        delta = std::isfinite(delta) ? settings.al_gamma * delta : std::abs(dJ);
        info.multipliers_updated = true;
      }
    } else {
      ++r.rejected_steps;
    }
    // Polish: a rejected step whose predicted change is below the SOCP's own accuracy ends
    // the loop (stalled); the caller's check decides whether the iterate is good enough.
    if (accurate && !info.accepted &&
        std::abs(dL) <= kStallFactor * settings.socp.tol_gap_rel * std::max(1.0, std::abs(f_ref))) {
      r.history.push_back(info);
      if (callback) callback(info);
      stalled = true;
      return false;
    }
    if (!converged) {
      if (!info.accepted || rho < settings.rho1)
        radius = std::max(settings.tr_radius_min, radius / settings.tr_shrink);
      else if (rho >= settings.rho2)
        radius = std::min(settings.tr_radius_max, radius * settings.tr_grow);
    }
    const double t_def = seconds_since(t0);
    info.discretisation_time_s += t_def;
    r.discretisation_time_s += t_def;
    r.history.push_back(info);
    if (callback) callback(info);
    if (converged) return true;
  }
  return false;
}

// Phase 1 converges SCvx* on the RK4 discretisation; with Settings::continuous_time the
// rounds of docs/scvx.md §3.3 follow: polish against the Dormand–Prince flow, check the path
// constraints between the nodes and the re-integration miss, tighten the violated node bounds
// (or the polish tolerance) and continue from the current iterate.
void Solver::Impl::run_augmented_lagrangian(Result& r, double nan) noexcept {
  al_w = settings.al_w0;
  lambda.setZero();
  accurate = false;
  flow_corr.setZero();
  tighten.setZero();
  write_path_bounds();
  bool stalled = false;
  if (!al_loop(r, nan, settings.max_iterations, settings.feas_tol, false, stalled)) {
    if (r.status == Status::Unsolved) r.status = Status::MaxIterations;
    return;
  }
  if (!settings.continuous_time) {
    r.status = Status::Converged;
    return;
  }
  const int phase1 = r.iterations;
  accurate = true;
  double polish_tol = settings.polish_feas_tol;
  bool restore = false;
  for (int round = 0;; ++round) {
    radius = std::max(radius, settings.tr_radius0);
    const int budget = settings.max_polish_iterations - (r.iterations - phase1);
    const bool ok = budget > 0 && (al_loop(r, nan, budget, polish_tol, restore, stalled) ||
                                   (stalled && r.status == Status::Unsolved));
    r.polish_iterations = r.iterations - phase1;
    // The check of the iterate that is returned (the reference), whatever happened.
    checker->run(U_ref, sigma_ref, r.path_check);
    if (!ok) {
      if (r.status == Status::Unsolved) r.status = Status::MaxIterations;
      return;
    }
    const PathCheck& c = r.path_check;
    const bool path_ok = c.finite && c.worst() <= settings.path_tol;
    const bool miss_ok = c.finite && c.terminal.position <= settings.terminal_tol &&
                         c.terminal.velocity <= settings.terminal_tol;
    if (path_ok && miss_ok) {
      r.status = Status::Converged;
      return;
    }
    if (round >= settings.max_path_rounds) {
      r.status = path_ok ? Status::TerminalMiss : Status::PathViolation;
      return;
    }
    ++r.path_rounds;
    if (!path_ok && !tighten_from_check()) {
      r.status = Status::PathViolation;  // violated where no node bound can move
      return;
    }
    restore = !path_ok;
    if (!miss_ok) polish_tol *= 1e-2;
  }
}

StateVector Solver::Impl::accurate_flow(int k, const StateVector& x_frame, const InputVector& u0,
                                        const InputVector& u1, double sigma) noexcept {
  const double dtau = 1.0 / static_cast<double>(K - 1);
  const double tau_k = static_cast<double>(k) * dtau;
  StateVector x = from_frame(settings.velocity_frame, x_frame);
  const auto rhs = [&](double tau, const StateVector& xs, StateVector& dx) {
    const double lp = std::clamp((tau - tau_k) / dtau, 0.0, 1.0);
    const InputVector u = (1.0 - lp) * u0 + lp * u1;
    model.dynamics(xs, u, dx);
    dx *= sigma;
  };
  flow_ode.reset();  // the same steps for the same interval, whatever was integrated before
  const auto res = flow_ode.integrate(rhs, tau_k, tau_k + dtau, x);
  if (res.status != math::IntegratorStatus::Success) x.setConstant(std::nan(""));
  return to_frame(settings.velocity_frame, x);
}

// A bound with margin −v < path_margin on interval k (violated: v > 0) is lowered by
// v + path_margin (in its cone's units) at nodes k and k + 1, except where the node's state is
// imposed (x(0), imposed final entries): there the bound cannot move the solution.
bool Solver::Impl::tighten_from_check() noexcept {
  using Row = detail::PathChecker::Row;
  const Eigen::MatrixXd& v = checker->interval_violation();
  const auto fixed = [&](int offset, int size) {
    bool all = true;
    for (int i = offset; i < offset + size; ++i)
      all &= problem.final_fixed[static_cast<std::size_t>(i)];
    return all;
  };
  const bool end_fixed[Row::kMass] = {fixed(models::Rocket6DoF::kRate, 3),
                                      fixed(models::Rocket6DoF::kPosition, 3),
                                      fixed(models::Rocket6DoF::kAttitude + 1, 2), false};
  bool any = false;
  for (int c = 0; c < Row::kMass; ++c) {
    const double unit = c == Row::kTilt ? tilt_unit : 1.0;
    const bool state = c != Row::kThrustMin;
    for (int k = 0; k + 1 < K; ++k) {
      // Every interval closer to its bound than path_margin is pushed back to it, so the
      // nearly active neighbours of a violated interval are not the next round's violations.
      if (!(v(c, k) + settings.path_margin > 0.0)) continue;
      const double add = unit * (v(c, k) + settings.path_margin);
      for (const int node : {k, k + 1}) {
        if (state && (node == 0 || (node == K - 1 && end_fixed[c]))) continue;
        if (row_path[c][static_cast<std::size_t>(node)] < 0) continue;
        tighten(c, node) += add;
        any = true;
      }
    }
  }
  write_path_bounds();
  return any;
}

}  // namespace hoclbf::scvx
