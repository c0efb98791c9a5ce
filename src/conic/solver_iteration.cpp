// Primal–dual interior-point method on the homogeneous embedding with a quadratic objective
// (Clarabel: Goulart & Chen 2024): the predictor–corrector iteration run() and its steps.
// Algorithm summary and every constant: docs/conic.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <span>

#include "solver_impl.hpp"

namespace hoclbf::conic {

namespace {

using detail::KktStatus;
using Eigen::VectorXd;

// The constant solve's looser floor (run(), docs/conic.md §KKT backends): floor·τ/(10·|Δτ|) from
// the last iteration's Δτ, at most 10³·floor. This iteration's Δτ is only guessed: a smaller
// safety factor loosens more but is caught out by a larger Δτ more often, and each miss costs a
// second constant solve; 10 balances the two. The cap bounds the loosening after a tiny Δτ, where
// the check against this iteration's Δτ is the only safeguard and looser floors save little more.
constexpr double kConstantFloorSafety = 10.0;
constexpr double kMaxConstantFloorScale = 1e3;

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

// y = A x row by row (a register sum per row; scattering over the columns stalls on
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
  // The Result already written (by finish, or by classify): its time, the verbose status line.
  auto finish_classified = [&]() -> const Result& {
    result.solve_time_s = std::chrono::duration<double>(clock::now() - t0).count();
    if (st.verbose) {
      // %.*s with a null pointer is undefined even at precision 0: {} has no data().
      const std::string_view msg = result.message;
      std::printf("status: %s (%.*s), iterations %d, time %.3e s\n",
                  std::string_view(to_string(result.status)).data(), static_cast<int>(msg.size()),
                  msg.empty() ? "" : msg.data(), result.iterations, result.solve_time_s);
    }
    return result;
  };
  auto finish = [&](Status status, std::string_view msg) -> const Result& {
    write_result(status);
    result.message = msg;
    return finish_classified();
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
    if (!in_rerun && classify(false)) return finish_classified();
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
    // otherwise no test can pass and the norms (a pass over the iterate and residuals) wait.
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
    if (test_dual_infeasible(st.tol_infeas_abs, st.tol_infeas_rel)) {
      if (in_rerun) return finish(Status::DualInfeasible, {});
      write_result(Status::DualInfeasible);
      classify(true);  // primal infeasibility wins (solver_classify.cpp)
      return finish_classified();
    }
    if (stop != Stop::None) break;
    if (iter >= st.max_iter) {
      stop = Stop::MaxIter;
      break;
    }
    // No clock read per iteration without a limit (the default): nothing would use it, and a
    // clock read is not free against an iteration of a few microseconds.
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
    // A Δτ larger than the guess (rare: the guess carries kConstantFloorSafety): the constant
    // solve again at the plain floor, and the direction finished with it.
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
    // Near the end the predictor step alone usually lands inside every tolerance, so a trial
    // there rarely costs its residual pass in vain: when the step would bring the gap within
    // tolerance — the gap shrinks about like 1 − step — the stopping tests run at that point,
    // and a pass ends the solve without the corrector, a third of an iteration.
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

  // Reduced-accuracy fallbacks at the last iterate, after the certificates the data decide
  // (inconsistent equality rows, lines of unbounded cost: solver_classify.cpp).
  if (!norms_current) compute_norms();
  if (stop != Stop::Time && !in_rerun && classify(false)) return finish_classified();
  if (std::isfinite(met.pcost) && std::isfinite(met.dcost)) {
    if (test_solved(st.reduced_tol_gap_abs, st.reduced_tol_gap_rel, st.reduced_tol_feas,
                    st.reduced_tol_ktratio))
      return finish(Status::AlmostSolved, "reduced accuracy");
    if (test_primal_infeasible(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel))
      return finish(Status::AlmostPrimalInfeasible, "reduced accuracy");
    if (test_dual_infeasible(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel)) {
      if (in_rerun) return finish(Status::AlmostDualInfeasible, "reduced accuracy");
      write_result(Status::AlmostDualInfeasible);
      result.message = "reduced accuracy";
      classify(true);
      return finish_classified();
    }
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

}  // namespace hoclbf::conic
