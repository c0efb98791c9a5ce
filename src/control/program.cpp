// The immutable part of a controller (docs/control.md §Program and workspace): spec
// validation, the relative-degree check and the per-step program's layout and pattern
// (docs/method.md §4).
#include <algorithm>
#include <random>
#include <unordered_set>

#include "atom_table.hpp"
#include "controller_impl.hpp"

namespace hoclbf::control {

using detail::num;

std::string_view to_string(Mode m) {
  return m == Mode::Hoclbf ? "hoclbf" : "base";
}

std::string_view to_string(StepStatus s) {
  switch (s) {
    case StepStatus::Solved:
      return "solved";
    case StepStatus::ReducedAccuracy:
      return "reduced_accuracy";
    case StepStatus::Infeasible:
      return "infeasible";
    case StepStatus::Nonconvex:
      return "nonconvex";
    case StepStatus::SolverFailed:
      return "solver_failed";
    case StepStatus::InvalidState:
      return "invalid_state";
  }
  return "unknown";
}

InputLimits& InputLimits::box(int i, double lo, double hi, std::string name) {
  if (name.empty()) {
    // (string concatenation here trips a GCC 12 -Wrestrict false positive)
    std::array<char, 32> buf{};
    std::snprintf(buf.data(), buf.size(), "u%d", i);
    name = buf.data();
  }
  Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(i + 1);
  if (std::isfinite(lo)) {
    a(i) = -1.0;
    linear.push_back({name + "_min", a, -lo});
  }
  if (std::isfinite(hi)) {
    a(i) = 1.0;
    linear.push_back({name + "_max", a, hi});
  }
  return *this;
}

void Program::Data::validate_specs() {
  auto finite = [](double v) { return std::isfinite(v); };
  std::unordered_set<std::string> names;
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    ClfSpec& c = clfs[i];
    const std::string where = "clfs[" + std::to_string(i) + "] '" + c.name + "'";
    if (c.name.empty()) throw SetupError("clfs[" + std::to_string(i) + "]: name is empty");
    if (!names.insert(c.name).second) throw SetupError(where + ": duplicate name");
    if (c.relative_degree < 1 || c.relative_degree > kMaxRelativeDegree)
      throw SetupError(where + ": relative_degree = " + std::to_string(c.relative_degree) +
                       " outside [1, " + std::to_string(kMaxRelativeDegree) + "]");
    if (c.group_dim < 1)
      throw SetupError(where + ": group_dim = " + std::to_string(c.group_dim) + " must be ≥ 1");
    if (!c.group) throw SetupError(where + ": group function is empty");
    if (c.target.size() == 0) c.target = Eigen::VectorXd::Zero(c.group_dim);
    if (c.target.size() != c.group_dim)
      throw SetupError(where + ": target has size " + std::to_string(c.target.size()) +
                       ", expected group_dim = " + std::to_string(c.group_dim));
    if (!c.target.allFinite()) throw SetupError(where + ": target is not finite");
    if (!(c.scale > 0.0)) throw SetupError(where + ": scale = " + num(c.scale) + " must be > 0");
    if (!finite(c.gains.kp) || !finite(c.gains.ki) || !finite(c.gains.kd))
      throw SetupError(where + ": gains must be finite");
    if (!(c.delta_weight >= 0.0) || !finite(c.delta_weight))
      throw SetupError(where + ": delta_weight = " + num(c.delta_weight) + " must be ≥ 0");
    if (!finite(c.hoclbf.rate_reward)) throw SetupError(where + ": rate_reward is not finite");
    if (!finite(c.base.rate_fixed)) throw SetupError(where + ": rate_fixed is not finite");
    if (!finite(c.hoclbf.rate_min) || !finite(c.hoclbf.rate_max) ||
        c.hoclbf.rate_min > c.hoclbf.rate_max)
      throw SetupError(where + ": rate_min = " + num(c.hoclbf.rate_min) + ", rate_max = " +
                       num(c.hoclbf.rate_max) + " must be finite with rate_min ≤ rate_max");
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const CbfSpec& c = cbfs[k];
    const std::string where = "cbfs[" + std::to_string(k) + "] '" + c.name + "'";
    if (c.name.empty()) throw SetupError("cbfs[" + std::to_string(k) + "]: name is empty");
    if (!names.insert(c.name).second) throw SetupError(where + ": duplicate name");
    if (c.relative_degree < 1 || c.relative_degree > kMaxRelativeDegree)
      throw SetupError(where + ": relative_degree = " + std::to_string(c.relative_degree) +
                       " outside [1, " + std::to_string(kMaxRelativeDegree) + "]");
    if (!c.h) throw SetupError(where + ": h is empty");
    if (c.alpha1) {
      if (c.relative_degree != 2)
        throw SetupError(where + ": alpha1 needs relative_degree = 2, got " +
                         std::to_string(c.relative_degree));
      // Extended class-K at a few points: α(0) = 0 and a positive, finite slope.
      double a0 = 0.0, s0 = 0.0;
      c.alpha1.evaluate(0.0, a0, s0);
      if (!(std::abs(a0) <= 1e-12))
        throw SetupError(where + ": alpha1(0) = " + num(a0) + ", expected 0 (class-K)");
      for (double h : {-1.0, 0.0, 1e-3, 1.0, 10.0, 100.0}) {
        double a = 0.0, slope = 0.0;
        c.alpha1.evaluate(h, a, slope);
        if (!std::isfinite(a) || !(slope > 0.0) || !std::isfinite(slope))
          throw SetupError(where + ": alpha1 is not increasing and finite at h = " + num(h) +
                           " (alpha1 = " + num(a) + ", slope " + num(slope) + ")");
      }
    }
    if (c.alpha2) {
      if (!c.alpha1) throw SetupError(where + ": alpha2 needs alpha1");
      double a0 = 0.0, s0 = 0.0;
      c.alpha2.evaluate(0.0, a0, s0);
      if (!(std::abs(a0) <= 1e-12))
        throw SetupError(where + ": alpha2(0) = " + num(a0) + ", expected 0 (class-K)");
      for (double psi : {-1.0, 0.0, 1e-3, 1.0, 10.0, 100.0}) {
        double a = 0.0, slope = 0.0;
        c.alpha2.evaluate(psi, a, slope);
        if (!std::isfinite(a) || !(slope > 0.0) || !std::isfinite(slope))
          throw SetupError(where + ": alpha2 is not increasing and finite at psi = " + num(psi) +
                           " (alpha2 = " + num(a) + ", slope " + num(slope) + ")");
      }
    }
    const int m = class_k_count(c);
    auto expand = [&](double scalar, const std::vector<double>& v, const char* field) {
      if (!v.empty() && static_cast<int>(v.size()) != m)
        throw SetupError(where + ": " + field + " has size " + std::to_string(v.size()) +
                         (c.alpha1 ? ", expected 1 (one class-K coefficient with alpha1)"
                                   : ", expected relative_degree = " + std::to_string(m)));
      Eigen::VectorXd out = Eigen::VectorXd::Constant(m, scalar);
      for (std::size_t j = 0; j < v.size(); ++j) out(static_cast<Eigen::Index>(j)) = v[j];
      for (int j = 0; j < m; ++j)
        if (!finite(out(j)))
          throw SetupError(where + ": " + field + "[" + std::to_string(j) + "] = " + num(out(j)) +
                           " is not finite");
      return out;
    };
    p_reward.push_back(expand(c.hoclbf.reward, c.hoclbf.reward_k, "reward_k"));
    p_min.push_back(expand(c.hoclbf.p_min, c.hoclbf.p_min_k, "p_min_k"));
    p_max.push_back(expand(c.hoclbf.p_max, c.hoclbf.p_max_k, "p_max_k"));
    p_fixed.push_back(expand(c.base.p_fixed, c.base.p_fixed_k, "p_fixed_k"));
    if (c.hoclbf.invariance_row && c.relative_degree != 2)
      throw SetupError(where + ": invariance_row needs relative_degree = 2, got " +
                       std::to_string(c.relative_degree));
    if (!(c.slack_weight >= 0.0) || !finite(c.slack_weight))
      throw SetupError(where + ": slack_weight = " + num(c.slack_weight) + " must be ≥ 0");
    for (int j = 0; j < m; ++j)
      if (p_min.back()(j) > p_max.back()(j))
        throw SetupError(where + ": p_min[" + std::to_string(j) + "] = " + num(p_min.back()(j)) +
                         " > p_max = " + num(p_max.back()(j)));
  }
  // Settings.
  ControllerSettings& s = settings;
  if (s.H.size() == 0) s.H = Eigen::MatrixXd::Identity(m_u, m_u);
  auto check_weight = [&](const Eigen::MatrixXd& M, const char* field) {
    if (M.rows() != m_u || M.cols() != m_u)
      throw SetupError(std::string("settings.") + field + " is " + std::to_string(M.rows()) + "×" +
                       std::to_string(M.cols()) + ", expected " + std::to_string(m_u) + "×" +
                       std::to_string(m_u));
    if (!M.allFinite()) throw SetupError(std::string("settings.") + field + " is not finite");
    if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + M.cwiseAbs().maxCoeff()))
      throw SetupError(std::string("settings.") + field + " is not symmetric");
    const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff();
    if (lmin < -1e-12 * (1.0 + M.cwiseAbs().maxCoeff()))
      throw SetupError(std::string("settings.") + field +
                       " is not positive semidefinite (smallest eigenvalue " + num(lmin) + ")");
  };
  check_weight(s.H, "H");
  if (s.W.size() != 0) check_weight(s.W, "W");
  u_ref = Eigen::VectorXd::Zero(m_u);
  if (s.u_ref.size() != 0) {
    if (s.u_ref.size() != m_u || !s.u_ref.allFinite())
      throw SetupError("settings.u_ref must be finite with size " + std::to_string(m_u));
    u_ref = s.u_ref;
  }
  fallback_u = Eigen::VectorXd::Zero(m_u);
  if (s.fallback_input.size() != 0) {
    if (s.fallback_input.size() != m_u || !s.fallback_input.allFinite())
      throw SetupError("settings.fallback_input must be finite with size " + std::to_string(m_u));
    fallback_u = s.fallback_input;
  }
  if (!(s.theorem1_tolerance >= 0.0)) throw SetupError("settings.theorem1_tolerance must be ≥ 0");
  if (!(s.certificate_threshold > 0.0 && s.certificate_threshold < 1.0))
    throw SetupError("settings.certificate_threshold must be in (0, 1)");
  if (s.relative_degree_samples < 0)
    throw SetupError("settings.relative_degree_samples must be ≥ 0");
  // Input limits.
  for (std::size_t i = 0; i < limits.linear.size(); ++i) {
    LinearInputLimit& l = limits.linear[i];
    const std::string where = "limits.linear[" + std::to_string(i) + "] '" + l.name + "'";
    if (l.name.empty()) throw SetupError(where + ": name is empty");
    if (l.a.size() > m_u)
      throw SetupError(where + ": a has size " + std::to_string(l.a.size()) + " > input_dim " +
                       std::to_string(m_u));
    if (!l.a.allFinite() || !std::isfinite(l.b)) throw SetupError(where + ": not finite");
    Eigen::RowVectorXd padded = Eigen::RowVectorXd::Zero(m_u);
    padded.head(l.a.size()) = l.a;
    l.a = padded;
  }
  for (std::size_t i = 0; i < limits.cones.size(); ++i) {
    const ConeInputLimit& c = limits.cones[i];
    const std::string where = "limits.cones[" + std::to_string(i) + "] '" + c.name + "'";
    if (c.name.empty()) throw SetupError(where + ": name is empty");
    if (c.G.cols() != m_u || c.G.rows() < 1 || c.g.size() != c.G.rows() || c.c.size() != m_u)
      throw SetupError(where + ": G must be k×" + std::to_string(m_u) +
                       " (k ≥ 1), g of size k, c of size " + std::to_string(m_u) + "; got G " +
                       std::to_string(c.G.rows()) + "×" + std::to_string(c.G.cols()) + ", g " +
                       std::to_string(c.g.size()) + ", c " + std::to_string(c.c.size()));
    if (!c.G.allFinite() || !c.g.allFinite() || !c.c.allFinite() || !std::isfinite(c.d))
      throw SetupError(where + ": not finite");
  }
}

void Program::Data::check_relative_degrees(const Eigen::VectorXd& x_nominal) const {
  LieDerivativeEngine engine_(system);
  LieDerivativeEngine* engine = &engine_;
  ClfRuntime rt(clfs);
  std::vector<Eigen::VectorXd> s_now;
  for (const ClfSpec& c : clfs) s_now.push_back(Eigen::VectorXd::Zero(c.group_dim));
  if (x_nominal.size() != n)
    throw SetupError("x_nominal has size " + std::to_string(x_nominal.size()) + ", expected " +
                     std::to_string(n));
  if (!x_nominal.allFinite()) throw SetupError("x_nominal is not finite");
  std::mt19937 gen(settings.relative_degree_seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double spread = settings.relative_degree_spread;
  std::vector<Eigen::VectorXd> states{x_nominal};
  for (int s = 0; s < settings.relative_degree_samples; ++s) {
    Eigen::VectorXd x = x_nominal;
    for (int i = 0; i < n; ++i) x(i) += spread * (1.0 + std::abs(x(i))) * U(gen);
    states.push_back(x);
  }
  const double tol = settings.relative_degree_tolerance;
  // A declaration below the true degree: the input is absent from the row h⁽ᵐ⁾ at x_nominal
  // and at every sample, so the row could not act on the system (a barrier would not hold).
  // The detected degree is the smallest over the states (the generic one: a state where the
  // input happens to vanish in h⁽ᵐ⁾ does not count against a right declaration).
  auto refuse_too_low = [&](const char* kind, const std::string& name, int declared, int detected) {
    if (detected <= declared) return;
    std::string msg = std::string(kind) + " " + name + ": declared relative degree " +
                      std::to_string(declared) + " is lower than its true one (detected ";
    msg += detected > kMaxRelativeDegree ? "none: the input appears in no derivative up to order " +
                                               std::to_string(kMaxRelativeDegree)
                                         : std::to_string(detected);
    msg += " at x_nominal and " + std::to_string(states.size() - 1) +
           " sample states): the row would not contain the input";
    throw SetupError(msg);
  };
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    // The CLF depends on s_d; a random s_d away from s(x) keeps ∇V ≠ 0 so the check bites.
    detail::ClfShared& sh = *rt.shared[i];
    int detected = kMaxRelativeDegree + 1;
    for (const Eigen::VectorXd& x : states) {
      clfs[i].group(x, s_now[i]);
      sh.s_d = s_now[i];
      for (int j = 0; j < sh.s_d.size(); ++j)
        sh.s_d(j) += (0.5 + spread) * (1.0 + std::abs(sh.s_d(j))) * U(gen);
      engine->check_relative_degree(rt.field[i], clfs[i].relative_degree, clfs[i].name,
                                    std::span<const Eigen::VectorXd>(&x, 1), tol);
      detected = std::min(
          detected, engine->detect_relative_degree(rt.field[i], x, tol, clfs[i].relative_degree));
    }
    refuse_too_low("CLF", clfs[i].name, clfs[i].relative_degree, detected);
  }
  for (const CbfSpec& c : cbfs) {
    engine->check_relative_degree(c.h, c.relative_degree, c.name, states, tol);
    int detected = kMaxRelativeDegree + 1;
    for (const Eigen::VectorXd& x : states)
      detected = std::min(detected, engine->detect_relative_degree(c.h, x, tol, c.relative_degree));
    refuse_too_low("CBF", c.name, c.relative_degree, detected);
  }
}

// Variables: [u | t (atoms) | δ (relaxed CLFs) | c (HOCLBF) | p̃ (HOCLBF) | σ (soft CBFs)].
// Rows: nonnegative block [CLF | CBF | HOCBF invariance | c bounds | p̃ bounds | σ ≥ 0 | input
// linear | t ≥ 0 for √], then second-order cones [input cones | atom cones]. See docs/control.md.
void Program::Data::build_program() {
  const bool opt = settings.mode == Mode::Hoclbf;
  ProgramLayout& L = layout;
  L.u_offset = 0;
  L.atom_offset = m_u;
  L.delta_offset = m_u + n_atoms;
  int nv = L.delta_offset;
  L.delta_index.assign(clfs.size(), -1);
  for (std::size_t i = 0; i < clfs.size(); ++i)
    if (clfs[i].relaxed) L.delta_index[i] = nv++;
  L.c_offset = nv;
  L.c_index.assign(clfs.size(), -1);
  if (opt)
    for (std::size_t i = 0; i < clfs.size(); ++i) L.c_index[i] = nv++;
  L.p_offset = nv;
  int np = 0;
  for (const CbfSpec& c : cbfs) {
    L.cbf_p_offset.push_back(np);
    np += class_k_count(c);
  }
  if (opt) nv += np;
  L.slack_offset = nv;
  L.slack_index.assign(cbfs.size(), -1);
  L.invariance_slack_index.assign(cbfs.size(), -1);
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    if (!(cbfs[k].slack_weight > 0.0)) continue;
    L.slack_index[k] = nv++;
    if (opt && cbfs[k].hoclbf.invariance_row) L.invariance_slack_index[k] = nv++;
  }
  L.variable_count = nv;
  int nd = 0;
  for (const ClfSpec& c : clfs) {
    L.clf_desired_offset.push_back(nd);
    nd += c.group_dim;
  }
  // Variable names.
  L.variable_names.assign(nv, {});
  for (int i = 0; i < m_u; ++i) L.variable_names[i] = "u[" + std::to_string(i) + "]";
  for (int j = 0; j < n_atoms; ++j) L.variable_names[m_u + j] = "t[" + system.atoms()[j].name + "]";
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    if (L.delta_index[i] >= 0) L.variable_names[L.delta_index[i]] = "delta[" + clfs[i].name + "]";
    if (L.c_index[i] >= 0) L.variable_names[L.c_index[i]] = "c[" + clfs[i].name + "]";
  }
  if (opt)
    for (std::size_t k = 0; k < cbfs.size(); ++k)
      for (int j = 0; j < class_k_count(cbfs[k]); ++j)
        L.variable_names[L.p_offset + L.cbf_p_offset[k] + j] =
            "p[" + cbfs[k].name + "][" + std::to_string(j + 1) + "]";
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    if (L.slack_index[k] >= 0) L.variable_names[L.slack_index[k]] = "sigma[" + cbfs[k].name + "]";
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    if (L.invariance_slack_index[k] >= 0)
      L.variable_names[L.invariance_slack_index[k]] = "sigma[" + cbfs[k].name + " invariance]";

  struct Entry {
    int row, col;
    double value;
  };
  std::vector<Entry> entries;
  std::vector<double> bvec;
  int row = 0;
  auto new_row = [&](const std::string& name, int constraint, double bval) {
    L.row_names.push_back(name);
    row_constraint.push_back(constraint);
    bvec.push_back(bval);
    return row++;
  };
  auto new_constraint = [&](const std::string& name) {
    constraint_names.push_back(name);
    return static_cast<int>(constraint_names.size()) - 1;
  };
  // Dynamic entries get placeholder 1.0 so no pattern entry is ever a stored zero at setup.
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    const std::string name = clfs[i].name + (clfs[i].relative_degree >= 2 ? " HOCLF" : " CLF");
    const int r = new_row(name, new_constraint(name), 0.0);
    L.clf_row.push_back(r);
    for (int j = 0; j < n_w; ++j) entries.push_back({r, j, 1.0});
    if (L.delta_index[i] >= 0) entries.push_back({r, L.delta_index[i], -1.0});
    if (L.c_index[i] >= 0) entries.push_back({r, L.c_index[i], 1.0});
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const std::string name = cbfs[k].name + (cbfs[k].relative_degree >= 2 ? " HOCBF" : " CBF");
    const int r = new_row(name, new_constraint(name), 0.0);
    L.cbf_row.push_back(r);
    for (int j = 0; j < n_w; ++j) entries.push_back({r, j, 1.0});
    if (opt)
      for (int j = 0; j < class_k_count(cbfs[k]); ++j)
        entries.push_back({r, L.p_offset + L.cbf_p_offset[k] + j, 1.0});
    // ψ_m + σ ≥ 0 ⇔ −aᵀw − … − σ ≤ a₀: a constant entry, also in the switched-off 0 ≤ 1.
    if (L.slack_index[k] >= 0) entries.push_back({r, L.slack_index[k], -1.0});
  }
  L.invariance_row.assign(cbfs.size(), -1);
  int n_invariance = 0;
  if (opt)
    for (std::size_t k = 0; k < cbfs.size(); ++k) {
      if (!cbfs[k].hoclbf.invariance_row) continue;
      const std::string name = cbfs[k].name + " HOCBF invariance";
      const int r = new_row(name, new_constraint(name), 0.0);
      L.invariance_row[k] = r;
      entries.push_back({r, L.p_offset + L.cbf_p_offset[k], 1.0});
      // Its own slack: ḣ does not depend on the input, so this slack is fixed by the state,
      // and shared with the HOCBF row it would relax that row as well.
      if (L.invariance_slack_index[k] >= 0)
        entries.push_back({r, L.invariance_slack_index[k], -1.0});
      ++n_invariance;
    }
  if (opt) {
    for (std::size_t i = 0; i < clfs.size(); ++i) {
      const int id = new_constraint("c_bounds[" + clfs[i].name + "]");
      int r = new_row(constraint_names[id], id, clfs[i].hoclbf.rate_max);
      entries.push_back({r, L.c_index[i], 1.0});
      r = new_row(constraint_names[id], id, -clfs[i].hoclbf.rate_min);
      entries.push_back({r, L.c_index[i], -1.0});
    }
    for (std::size_t k = 0; k < cbfs.size(); ++k) {
      const int id = new_constraint("p_bounds[" + cbfs[k].name + "]");
      for (int j = 0; j < class_k_count(cbfs[k]); ++j) {
        const int col = L.p_offset + L.cbf_p_offset[k] + j;
        int r = new_row(constraint_names[id], id, p_max[k](j));
        entries.push_back({r, col, 1.0});
        r = new_row(constraint_names[id], id, -p_min[k](j));
        entries.push_back({r, col, -1.0});
      }
    }
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    if (L.slack_index[k] < 0) continue;
    const std::string name = "slack[" + cbfs[k].name + "]";
    const int id = new_constraint(name);
    int r = new_row(name, id, 0.0);
    entries.push_back({r, L.slack_index[k], -1.0});
    if (L.invariance_slack_index[k] >= 0) {
      r = new_row(name, id, 0.0);
      entries.push_back({r, L.invariance_slack_index[k], -1.0});
    }
  }
  for (const LinearInputLimit& l : limits.linear) {
    const int r = new_row(l.name, new_constraint(l.name), l.b);
    for (int j = 0; j < m_u; ++j)
      if (l.a(j) != 0.0) entries.push_back({r, j, l.a(j)});
  }
  // Atom rows from the atom table (docs/control.md §Atoms): orthant rows here, cones below.
  struct Sink final : detail::RowSink {
    decltype(new_row)& add_row;
    std::vector<Entry>& out;
    std::vector<conic::Cone>* cones = nullptr;
    Sink(decltype(new_row)& r, std::vector<Entry>& e) : add_row(r), out(e) {}
    int row(const std::string& name, double b) override { return add_row(name, -1, b); }
    void entry(int r, int c, double v) override { out.push_back({r, c, v}); }
    void cone(int dim) override {
      if (cones == nullptr) throw SetupError("atom table: a cone among the orthant rows");
      cones->push_back({conic::ConeType::SecondOrder, dim});
    }
  } sink(new_row, entries);
  for (int j = 0; j < n_atoms; ++j) {
    const Atom& a = system.atoms()[j];
    const detail::AtomRule& rule = detail::atom_rule(a.kind);
    if (rule.orthant_rows != nullptr) rule.orthant_rows(a, m_u + j, sink);
  }
  const int n_nonneg = row;
  std::vector<conic::Cone> cones;
  if (n_nonneg > 0) cones.push_back({conic::ConeType::Nonnegative, n_nonneg});
  for (const ConeInputLimit& c : limits.cones) {
    // s = (c u + d, G u + g) ∈ SOC  ⇔  A = −[c; G], b = [d; g].
    const int id = new_constraint(c.name);
    int r = new_row(c.name, id, c.d);
    for (int j = 0; j < m_u; ++j)
      if (c.c(j) != 0.0) entries.push_back({r, j, -c.c(j)});
    for (int k = 0; k < c.G.rows(); ++k) {
      r = new_row(c.name, id, c.g(k));
      for (int j = 0; j < m_u; ++j)
        if (c.G(k, j) != 0.0) entries.push_back({r, j, -c.G(k, j)});
    }
    cones.push_back({conic::ConeType::SecondOrder, 1 + static_cast<int>(c.G.rows())});
  }
  sink.cones = &cones;
  for (int j = 0; j < n_atoms; ++j) {
    const Atom& a = system.atoms()[j];
    detail::atom_rule(a.kind).cone_rows(a, m_u + j, sink);
  }
  const int n_rows = row;

  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(entries.size());
  for (const Entry& e : entries) trip.emplace_back(e.row, e.col, e.value);
  problem.A.resize(n_rows, nv);
  problem.A.setFromTriplets(trip.begin(), trip.end());
  problem.A.makeCompressed();
  problem.b = Eigen::Map<const Eigen::VectorXd>(bvec.data(), n_rows);
  problem.cones = cones;

  auto slot = [&](int r, int c) {
    const int* outer = problem.A.outerIndexPtr();
    const int* inner = problem.A.innerIndexPtr();
    const int* first = inner + outer[c];
    const int* last = inner + outer[c + 1];
    const int* it = std::lower_bound(first, last, r);
    return static_cast<int>(it - inner);
  };
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    for (int j = 0; j < n_w; ++j) clf_w_slot.push_back(slot(L.clf_row[i], j));
    clf_c_slot.push_back(opt ? slot(L.clf_row[i], L.c_index[i]) : -1);
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    for (int j = 0; j < n_w; ++j) cbf_w_slot.push_back(slot(L.cbf_row[k], j));
    if (opt)
      for (int j = 0; j < class_k_count(cbfs[k]); ++j)
        cbf_p_slot.push_back(slot(L.cbf_row[k], L.p_offset + L.cbf_p_offset[k] + j));
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    invariance_p_slot.push_back(
        L.invariance_row[k] >= 0 ? slot(L.invariance_row[k], L.p_offset + L.cbf_p_offset[k]) : -1);

  // Objective ½zᵀPz + qᵀz = uᵀ(H + W)u − 2u_refᵀWu + δᵀQδ − Pᵀp̃ − Rᵀc (+ const).
  std::vector<Eigen::Triplet<double>> ptrip;
  Eigen::MatrixXd Huu = settings.H;
  if (settings.W.size() != 0) Huu += settings.W;
  for (int j = 0; j < m_u; ++j)
    for (int i = 0; i <= j; ++i)
      if (Huu(i, j) != 0.0) ptrip.emplace_back(i, j, 2.0 * Huu(i, j));
  for (std::size_t i = 0; i < clfs.size(); ++i)
    if (L.delta_index[i] >= 0 && clfs[i].delta_weight != 0.0)
      ptrip.emplace_back(L.delta_index[i], L.delta_index[i], 2.0 * clfs[i].delta_weight);
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    for (int v : {L.slack_index[k], L.invariance_slack_index[k]})
      if (v >= 0) ptrip.emplace_back(v, v, 2.0 * cbfs[k].slack_weight);
  problem.P.resize(nv, nv);
  problem.P.setFromTriplets(ptrip.begin(), ptrip.end());
  problem.P.makeCompressed();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nv);
  if (settings.W.size() != 0) q.head(m_u) = -2.0 * settings.W * u_ref;
  if (opt) {
    for (std::size_t i = 0; i < clfs.size(); ++i) q(L.c_index[i]) = -clfs[i].hoclbf.rate_reward;
    for (std::size_t k = 0; k < cbfs.size(); ++k)
      for (int j = 0; j < class_k_count(cbfs[k]); ++j)
        q(L.p_offset + L.cbf_p_offset[k] + j) = -p_reward[k](j);
  }
  problem.q = q;
  {
    // Constant orthant rows (bounds and input limits) come after the CLF and CBF rows.
    const Eigen::MatrixXd dense(problem.A);
    const int first = static_cast<int>(clfs.size() + cbfs.size()) + n_invariance;
    for (int i = first; i < n_nonneg; ++i)
      for (int j = i + 1; j < n_nonneg; ++j) {
        const double ni = dense.row(i).norm(), nj = dense.row(j).norm();
        if (ni == 0.0 || nj == 0.0) continue;
        if ((dense.row(i) / ni + dense.row(j) / nj).norm() <= 1e-12)
          opposite_pairs.push_back({i, j, ni / nj});
      }
  }
  // The solver validates the pattern once here, so a workspace's setup cannot fail.
  try {
    conic::Solver check;
    check.setup(problem, settings.solver);
  } catch (const conic::InvalidProblem& e) {
    throw SetupError(std::string("controller program rejected by the conic solver: ") + e.what());
  }
}

ClassK braking_class_k(double braking, double linear_rate) {
  if (!(braking > 0.0) || !std::isfinite(braking) || !(linear_rate > 0.0) ||
      !std::isfinite(linear_rate))
    throw SetupError("braking class-K function: braking = " + num(braking) +
                     ", linear_rate = " + num(linear_rate) + " must be finite and > 0");
  const double k = std::sqrt(2.0 * braking);
  const double h0 = 2.0 * braking / (linear_rate * linear_rate);
  return ClassK([k, h0, linear_rate](const math::Dual<double>& h) {
    using std::sqrt;
    if (h.v < 0.0) return linear_rate * h;
    return k * h / sqrt(h + h0);
  });
}

ClfRuntime::ClfRuntime(const std::vector<ClfSpec>& clfs) {
  for (const ClfSpec& c : clfs) {
    auto sh = std::make_shared<detail::ClfShared>();
    sh->group = c.group;
    sh->scale = c.scale;
    sh->s_d = c.target;
    detail::for_each(sh->ws, [&](auto& v, auto) {
      v.resize(c.group_dim);
      v.setZero();
    });
    field.push_back(detail::make_clf_field(sh));
    shared.push_back(std::move(sh));
  }
}

Program::Program() : d_(std::make_unique<Data>()) {}
Program::~Program() = default;

std::shared_ptr<const Program> Program::build(System system, std::vector<ClfSpec> clfs,
                                              std::vector<CbfSpec> cbfs, InputLimits limits,
                                              ControllerSettings settings,
                                              const Eigen::VectorXd& x_nominal) {
  std::shared_ptr<Program> p(new Program());
  Data& D = *p->d_;
  D.system = std::move(system);
  D.clfs = std::move(clfs);
  D.cbfs = std::move(cbfs);
  D.limits = std::move(limits);
  D.settings = std::move(settings);
  D.n = D.system.state_dim();
  D.m_u = D.system.input_dim();
  D.n_atoms = D.system.atom_count();
  D.n_w = D.system.augmented_input_dim();
  if (D.n < 1) throw SetupError("controller: the system is empty (state_dim 0)");
  D.validate_specs();
  D.check_relative_degrees(x_nominal);
  D.build_program();
  return p;
}

const System& Program::system() const noexcept {
  return d_->system;
}
const std::vector<ClfSpec>& Program::clfs() const noexcept {
  return d_->clfs;
}
const std::vector<CbfSpec>& Program::cbfs() const noexcept {
  return d_->cbfs;
}
const InputLimits& Program::limits() const noexcept {
  return d_->limits;
}
const ControllerSettings& Program::settings() const noexcept {
  return d_->settings;
}
const ProgramLayout& Program::layout() const noexcept {
  return d_->layout;
}
const conic::Problem& Program::pattern() const noexcept {
  return d_->problem;
}

}  // namespace hoclbf::control
