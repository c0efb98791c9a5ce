// The workspace of a controller (docs/control.md §Program and workspace): one step of the
// HOCLBF program of docs/method.md §4 — references, planner, derivatives, rows, solve.
#include <cmath>

#include "controller_impl.hpp"

namespace hoclbf::control {

using detail::kNaN;

// An inactive CBF's p̃ carry no reward (they are free in their bounds and do not pull the
// solution); the row itself is switched in step().
void Controller::Impl::set_cbf_active(int k, bool active) noexcept {
  const auto uk = static_cast<std::size_t>(k);
  cbf_on[uk] = active ? 1 : 0;
  if (settings.mode != Mode::Hoclbf) return;
  for (int j = 0; j < class_k_count(cbfs[uk]); ++j)
    q(layout.p_offset + layout.cbf_p_offset[uk] + j) = active ? -p_reward[uk](j) : 0.0;
}

void Controller::Impl::step(double t, const Eigen::VectorXd& x) {
  message.clear();
  result.iterations = 0;
  result.solve_time_s = 0.0;
  result.objective = kNaN;
  result.solver_status = conic::Status::Unsolved;
  result.clf_value.setConstant(kNaN);
  result.cbf_value.setConstant(kNaN);
  if (x.size() != n || !x.allFinite() || !std::isfinite(t)) {
    message.append(x.size() != n ? "invalid_state: state has the wrong size"
                                 : "invalid_state: state or time is not finite");
    fail(StepStatus::InvalidState);
    return;
  }
  if (reference) reference->update(t, x, *self);
  const ProgramLayout& L = layout;
  const bool opt = settings.mode == Mode::Hoclbf;
  // Planner (method.md §5), then every derivative (method.md §2–§3).
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    clfs[i].group(x, s_now[i]);
    detail::ClfShared& sh = *clf_runtime.shared[i];
    planners[i].desired(t, s_now[i], targets[i], sh.s_d);
    result.desired.segment(L.clf_desired_offset[i], clfs[i].group_dim) = sh.s_d;
  }
  engine->set_state(x);
  bool finite = engine->drift().allFinite() && engine->input_matrix().allFinite();
  for (std::size_t i = 0; i < clfs.size() && finite; ++i) {
    engine->evaluate(clf_runtime.field[i], clf_d[i]);
    result.clf_value(i) = clf_d[i].psi(0);
    if (!clf_d[i].finite()) {
      finite = false;
      message.append("invalid_state: non-finite derivative of CLF '");
      message.append(clfs[i].name);
      message.append("'");
    }
  }
  for (std::size_t k = 0; k < cbfs.size() && finite; ++k) {
    engine->evaluate(cbfs[k].h, cbf_d[k]);
    result.cbf_value(k) = cbf_d[k].psi(0);
    if (!cbf_d[k].finite()) {
      finite = false;
      message.append("invalid_state: non-finite derivative of CBF '");
      message.append(cbfs[k].name);
      message.append("'");
    }
  }
  if (!finite) {
    if (message.size == 0) message.append("invalid_state: non-finite dynamics f(x) or B(x)");
    fail(StepStatus::InvalidState);
    return;
  }
  if (!theorem1_check()) {
    fail(StepStatus::Nonconvex);
    return;
  }
  // CLF row: aᵀw + V·c − δ ≤ −a₀ − Σ_{k=1}^{m−1} V⁽ᵏ⁾ (− c_fixed V in Base mode).
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    const LieDerivatives& d = clf_d[i];
    for (int j = 0; j < n_w; ++j) A_values(clf_w_slot[i * n_w + j]) = d.a(j);
    double rhs = -d.a0;
    for (int k = 1; k < d.relative_degree; ++k) rhs -= d.psi(k);
    if (opt)
      A_values(clf_c_slot[i]) = d.psi(0);
    else
      rhs -= clfs[i].base.rate_fixed * d.psi(0);
    b(L.clf_row[i]) = rhs;
  }
  // CBF row: h⁽ᵐ⁾ + Σ_j p̃_j h⁽ᵐ⁻ʲ⁾ ≥ 0  ⇔  −aᵀw − Σ_j h⁽ᵐ⁻ʲ⁾ p̃_j ≤ a₀ (+ Σ p̃ h terms, Base).
  int pslot = 0;
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const LieDerivatives& d = cbf_d[k];
    const int m = d.relative_degree;
    if (!cbf_on[k]) {
      // Switched off: 0 ≤ 1 in the same pattern (the slack stays at 1, away from the cone
      // boundary).
      for (int j = 0; j < n_w; ++j) A_values(cbf_w_slot[k * n_w + j]) = 0.0;
      if (opt)
        for (int j = 0; j < class_k_count(cbfs[k]); ++j) A_values(cbf_p_slot[pslot++]) = 0.0;
      b(L.cbf_row[k]) = 1.0;
      if (invariance_p_slot[k] >= 0) {
        A_values(invariance_p_slot[k]) = 0.0;
        b(L.invariance_row[k]) = 1.0;
      }
      continue;
    }
    // Invariance row ḣ + (p̃₁/2)h ≥ 0  ⇔  −(h/2)·p̃₁ ≤ ḣ (HOCLBF, relative degree 2); with
    // alpha1 the invariant set does not depend on p̃₁ and the row is ψ₁ = ḣ + α₁(h) ≥ 0, set
    // below (its p̃₁ entry is 0 in the same pattern).
    if (invariance_p_slot[k] >= 0 && !cbfs[k].alpha1) {
      A_values(invariance_p_slot[k]) = -0.5 * d.psi(0);
      b(L.invariance_row[k]) = d.psi(1);
    }
    for (int j = 0; j < n_w; ++j) A_values(cbf_w_slot[k * n_w + j]) = -d.a(j);
    // Robust margin: ψ_m ≥ μ(x)  ⇔  … ≤ a₀ − μ (CbfSpec::margin).
    const double mu = cbfs[k].margin ? cbfs[k].margin(x) : 0.0;
    if (!(std::isfinite(mu) && mu >= 0.0)) {
      message.append("invalid_state: robust margin of CBF '");
      message.append(cbfs[k].name);
      message.append("' is not a finite number >= 0");
      fail(StepStatus::InvalidState);
      return;
    }
    double rhs = d.a0 - mu;
    if (cbfs[k].alpha1) {
      // ḧ + α₁'(h)ḣ + p̃₁ψ₁ ≥ 0 with ψ₁ = ḣ + α₁(h)  ⇔  −aᵀw − ψ₁p̃₁ ≤ a₀ + α₁'(h)ḣ.
      double alpha = 0.0, slope = 0.0;
      cbfs[k].alpha1.evaluate(d.psi(0), alpha, slope);
      const double psi1 = d.psi(1) + alpha;
      rhs += slope * d.psi(1);
      if (invariance_p_slot[k] >= 0) {  // ψ₁ ≥ 0  ⇔  0·p̃₁ ≤ ψ₁
        A_values(invariance_p_slot[k]) = 0.0;
        b(L.invariance_row[k]) = psi1;
      }
      // Second stage p̃₁α₂(ψ₁) (α₂(ψ) = ψ unless CbfSpec::alpha2 is set).
      double decay = psi1;
      if (cbfs[k].alpha2) {
        double slope2 = 0.0;
        cbfs[k].alpha2.evaluate(psi1, decay, slope2);
      }
      if (opt)
        A_values(cbf_p_slot[pslot++]) = -decay;
      else
        rhs += p_fixed[k](0) * decay;
      b(L.cbf_row[k]) = rhs;
      continue;
    }
    for (int j = 1; j <= m; ++j) {
      if (opt)
        A_values(cbf_p_slot[pslot++]) = -d.psi(m - j);
      else
        rhs += p_fixed[k](j - 1) * d.psi(m - j);
    }
    b(L.cbf_row[k]) = rhs;
  }
  solver.update_A(std::span<const double>(A_values.data(), A_values.size()));
  solver.update_b(std::span<const double>(b.data(), b.size()));
  solver.update_q(std::span<const double>(q.data(), q.size()));
  const conic::Result& r = solver.solve();
  result.solver_status = r.status;
  result.iterations = r.iterations;
  result.solve_time_s = r.solve_time_s;
  if (conic::is_solved(r.status) && r.x.allFinite()) {
    result.status =
        r.status == conic::Status::Solved ? StepStatus::Solved : StepStatus::ReducedAccuracy;
    result.objective = r.objective;
    fill_solution(r);
    result.message = message.view();
    return;
  }
  if (conic::is_infeasible(r.status)) {
    name_infeasibility(r);
    fail(StepStatus::Infeasible);
    return;
  }
  message.append("solver_failed: ");
  message.append(conic::to_string(r.status));
  if (!r.message.empty()) {
    message.append(" (");
    message.append(r.message);
    message.append(")");
  }
  fail(StepStatus::SolverFailed);
}

Controller::Impl::Impl(std::shared_ptr<const Program> prog)
    : program(std::move(prog)),
      P(program->data()),
      system(P.system),
      clfs(P.clfs),
      cbfs(P.cbfs),
      settings(P.settings),
      layout(P.layout),
      n(P.n),
      m_u(P.m_u),
      n_atoms(P.n_atoms),
      n_w(P.n_w),
      p_min(P.p_min),
      p_max(P.p_max),
      p_fixed(P.p_fixed),
      p_reward(P.p_reward),
      problem(P.problem),
      clf_w_slot(P.clf_w_slot),
      cbf_w_slot(P.cbf_w_slot),
      clf_c_slot(P.clf_c_slot),
      cbf_p_slot(P.cbf_p_slot),
      row_constraint(P.row_constraint),
      invariance_p_slot(P.invariance_p_slot),
      constraint_names(P.constraint_names),
      opposite_pairs(P.opposite_pairs),
      clf_runtime(P.clfs) {
  engine = std::make_unique<LieDerivativeEngine>(system);
  for (const ClfSpec& c : clfs) {
    clf_d.emplace_back(c.relative_degree, n_w);
    planners.emplace_back(c.group_dim, c.gains, c.quaternion);
    targets.push_back(c.target);
    s_now.push_back(Eigen::VectorXd::Zero(c.group_dim));
  }
  for (const CbfSpec& c : cbfs) cbf_d.emplace_back(c.relative_degree, n_w);
  A_values = Eigen::Map<const Eigen::VectorXd>(problem.A.valuePtr(), problem.A.nonZeros());
  b = problem.b;
  q = problem.q;
  u_ref = P.u_ref;
  last_u = P.fallback_u;
  z_work = Eigen::VectorXd::Zero(problem.A.rows());
  constraint_flag.assign(constraint_names.size(), 0);
  // Program::build set up a solver on this pattern already, so this cannot be rejected.
  solver.setup(problem, settings.solver);
  cbf_on.assign(cbfs.size(), 1);
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    if (!cbfs[k].active) set_cbf_active(static_cast<int>(k), false);
  const std::size_t nc = clfs.size(), nk = cbfs.size();
  StepResult& r = result;
  r.u = last_u;
  r.atoms = Eigen::VectorXd::Constant(n_atoms, kNaN);
  r.delta = Eigen::VectorXd::Constant(nc, kNaN);
  r.c = Eigen::VectorXd::Constant(nc, kNaN);
  int np = 0, nd = 0;
  for (const CbfSpec& c : cbfs) np += class_k_count(c);
  for (const ClfSpec& c : clfs) nd += c.group_dim;
  r.p = Eigen::VectorXd::Constant(np, kNaN);
  r.clf_value = Eigen::VectorXd::Constant(nc, kNaN);
  r.clf_margin = Eigen::VectorXd::Constant(nc, kNaN);
  r.cbf_value = Eigen::VectorXd::Constant(nk, kNaN);
  r.cbf_margin = Eigen::VectorXd::Constant(nk, kNaN);
  r.cbf_slack = Eigen::VectorXd::Constant(nk, kNaN);
  r.desired = Eigen::VectorXd::Constant(nd, kNaN);
  r.cbf_real_negative_roots.assign(nk, 0);
  message.clear();
  r.message = message.view();
}

Controller::Controller(std::shared_ptr<const Program> program) {
  if (!program) throw SetupError("controller: no program");
  impl_ = std::make_unique<Impl>(std::move(program));
  impl_->self = this;
}

Controller::Controller(System system, std::vector<ClfSpec> clfs, std::vector<CbfSpec> cbfs,
                       InputLimits limits, ControllerSettings settings,
                       const Eigen::VectorXd& x_nominal)
    : Controller(Program::build(std::move(system), std::move(clfs), std::move(cbfs),
                                std::move(limits), std::move(settings), x_nominal)) {}

Controller::~Controller() = default;
Controller::Controller(Controller&& other) noexcept : impl_(std::move(other.impl_)) {
  if (impl_) impl_->self = this;
}
Controller& Controller::operator=(Controller&& other) noexcept {
  impl_ = std::move(other.impl_);
  if (impl_) impl_->self = this;
  return *this;
}

const StepResult& Controller::step(double t, const Eigen::VectorXd& x) noexcept {
  impl_->step(t, x);
  return impl_->result;
}
const StepResult& Controller::result() const noexcept {
  return impl_->result;
}

void Controller::reset() noexcept {
  for (PidPlanner& p : impl_->planners) p.reset();
}

void Controller::reset(const Eigen::VectorXd& x0) noexcept {
  reset();
  if (impl_->reference) impl_->reference->reset(x0, *this);
}

void Controller::set_reference_source(std::unique_ptr<ReferenceSource> source) noexcept {
  impl_->reference = std::move(source);
}

ReferenceSource* Controller::reference_source() const noexcept {
  return impl_->reference.get();
}

bool Controller::set_cbf_active(int cbf, bool active) noexcept {
  if (cbf < 0 || cbf >= static_cast<int>(impl_->cbfs.size())) return false;
  impl_->set_cbf_active(cbf, active);
  return true;
}

bool Controller::cbf_active(int cbf) const noexcept {
  return cbf >= 0 && cbf < static_cast<int>(impl_->cbfs.size()) &&
         impl_->cbf_on[static_cast<std::size_t>(cbf)] != 0;
}

bool Controller::set_target(int clf, const Eigen::VectorXd& s_f) noexcept {
  if (clf < 0 || clf >= static_cast<int>(impl_->clfs.size())) return false;
  if (s_f.size() != impl_->targets[clf].size() || !s_f.allFinite()) return false;
  impl_->targets[clf] = s_f;
  return true;
}

bool Controller::set_reference_input(const Eigen::VectorXd& u_ref) noexcept {
  Impl& I = *impl_;
  if (u_ref.size() != I.m_u || !u_ref.allFinite()) return false;
  I.u_ref = u_ref;
  if (I.settings.W.size() != 0) I.q.head(I.m_u).noalias() = -2.0 * I.settings.W * I.u_ref;
  return true;
}

int Controller::clf_index(std::string_view name) const {
  for (std::size_t i = 0; i < impl_->clfs.size(); ++i)
    if (impl_->clfs[i].name == name) return static_cast<int>(i);
  return -1;
}
int Controller::cbf_index(std::string_view name) const {
  for (std::size_t i = 0; i < impl_->cbfs.size(); ++i)
    if (impl_->cbfs[i].name == name) return static_cast<int>(i);
  return -1;
}
const std::vector<ClfSpec>& Controller::clfs() const {
  return impl_->clfs;
}
const std::vector<CbfSpec>& Controller::cbfs() const {
  return impl_->cbfs;
}
const System& Controller::system() const {
  return impl_->system;
}
const ControllerSettings& Controller::settings() const {
  return impl_->settings;
}
const ProgramLayout& Controller::layout() const {
  return impl_->layout;
}
const conic::Problem& Controller::problem() const {
  return impl_->solver.problem();
}
const conic::Solver& Controller::solver() const {
  return impl_->solver;
}
const std::shared_ptr<const Program>& Controller::program() const noexcept {
  return impl_->program;
}

}  // namespace hoclbf::control
