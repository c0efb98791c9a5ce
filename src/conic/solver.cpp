// hoclbf::conic::Solver's public API: setup() validates, copies and allocates; update_*() write
// new numbers with the same patterns; solve() runs the interior-point method
// (solver_iteration.cpp).
#include <algorithm>
#include <cmath>
#include <memory>
#include <span>

#include "solver_impl.hpp"

namespace hoclbf::conic {

namespace {

using detail::ConeLayout;
using detail::KktStatus;

// Automatic values of Settings::equilibrate_tolerance and iterative_refinement_mu_fraction on
// the dense backend, where Ruiz passes and K₀ refinement steps are a large share of a solve and
// both can stop early at no cost in accuracy: once a pass moves no scale by more than 10 % the
// further passes barely change the conditioning, and a Newton direction needs an error well
// below μ, not 1e-12 (docs/conic.md §Design choices). The sparse backend keeps 0 for both: its
// factorisations dominate its time, so there is little to save, and ill-conditioned sparse
// problems need the full equilibration and refinement to reach full accuracy.
constexpr double kDenseEquilibrateTolerance = 0.1;
constexpr double kDenseRefinementMuFraction = 1e-2;

bool all_finite(std::span<const double> v) noexcept {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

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

Solver::Solver() : impl_(std::make_unique<Impl>()) {}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

void Solver::setup(const Problem& problem, const Settings& settings) {
  detail::validate(problem);
  detail::validate(settings);
  detail::validate_psd(problem);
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
  d.allocate_classification();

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
  // P ⪰ 0 needs P_jj ≥ 0: a cheap necessary check (the full one is setup's, docs/conic.md
  // §Problem checks); the tolerance never rejects a P that setup's check accepts.
  double max_abs = 0.0;
  for (double x : v) max_abs = std::max(max_abs, std::abs(x));
  const double floor = -detail::kPsdTolerance * static_cast<double>(d.n) * max_abs;
  for (int k : d.P_diag_pos)
    if (v[static_cast<std::size_t>(k)] < floor) {
      d.bad_P = true;
      d.bad_message = "update_P: a diagonal entry is negative (P must be positive semidefinite)";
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
