// The per-step HOCLBF program of docs/method.md §4 (layout and choices: docs/control.md).
#include "hoclbf/control/controller.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <unordered_set>

#include "hoclbf/control/lie_derivatives.hpp"

namespace hoclbf::control {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// V = scale‖s(x) − s_d‖² over a group, with per-scalar-type workspaces so the evaluation at
// any nesting depth writes into preallocated storage.
struct ClfShared {
  VectorField group;
  double scale = 0.5;
  Eigen::VectorXd s_d;
  detail::PerScalar<VecX> ws;
};

ScalarField make_clf_field(const std::shared_ptr<ClfShared>& sh) {
  return ScalarField([sh](const auto& x) {
    using S = typename std::remove_cvref_t<decltype(x)>::Scalar;
    VecX<S>& s = std::get<VecX<S>>(sh->ws);
    sh->group(x, s);
    S v(0.0);
    for (Eigen::Index i = 0; i < s.size(); ++i) {
      const S e = s(i) - sh->s_d(i);
      v += e * e;
    }
    return sh->scale * v;
  });
}

// True when s^m + p̃₁s^{m−1} + … + p̃ₘ has only real negative roots (method.md §3).
bool real_negative_roots(const double* p, int m) {
  for (int i = 0; i < m; ++i)
    if (!(p[i] > 0.0)) return false;  // Descartes: real negative roots need all p̃ > 0
  if (m == 1) return true;
  if (m == 2) return p[0] * p[0] >= 4.0 * p[1];
  auto check = [&](auto companion) {
    using M = decltype(companion);
    companion.setZero();
    for (int i = 0; i + 1 < m; ++i) companion(i + 1, i) = 1.0;
    for (int i = 0; i < m; ++i) companion(i, m - 1) = -p[m - 1 - i];
    Eigen::EigenSolver<M> es(companion, false);
    if (es.info() != Eigen::Success) return false;
    for (int i = 0; i < m; ++i) {
      const auto l = es.eigenvalues()(i);
      if (std::abs(l.imag()) > 1e-9 * (1.0 + std::abs(l)) || l.real() >= 0.0) return false;
    }
    return true;
  };
  if (m == 3) return check(Eigen::Matrix3d());
  return check(Eigen::Matrix4d());
}

// Appends text to a fixed buffer (no allocation); truncates silently at capacity.
struct MessageBuffer {
  std::array<char, 2048> data{};
  std::size_t size = 0;
  void clear() {
    size = 0;
    data[0] = '\0';
  }
  void append(std::string_view s) {
    const std::size_t n = std::min(s.size(), data.size() - 1 - size);
    std::copy_n(s.data(), n, data.data() + size);
    size += n;
    data[size] = '\0';
  }
  std::string_view view() const { return {data.data(), size}; }
};

}  // namespace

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

struct Controller::Impl {
  System system;
  std::vector<ClfSpec> clfs;
  std::vector<CbfSpec> cbfs;
  InputLimits limits;
  ControllerSettings settings;
  ProgramLayout layout;

  int n = 0, m_u = 0, n_atoms = 0, n_w = 0;
  std::unique_ptr<LieDerivativeEngine> engine;  // points at `system`: stable under moves

  // CLF runtime
  std::vector<std::shared_ptr<ClfShared>> clf_shared;
  std::vector<ScalarField> clf_field;
  std::vector<LieDerivatives> clf_d;
  std::vector<PidPlanner> planners;
  std::vector<Eigen::VectorXd> targets, s_now;
  // CBF runtime
  std::vector<LieDerivatives> cbf_d;
  std::vector<Eigen::VectorXd> p_min, p_max, p_fixed, p_reward;

  // Program data and slots in A's CSC value array.
  conic::Problem problem;
  conic::Solver solver;
  Eigen::VectorXd A_values, b, q;
  std::vector<int> clf_w_slot, cbf_w_slot;  // [row][j] flattened, n_w per row
  std::vector<int> clf_c_slot;              // per CLF (HOCLBF)
  std::vector<int> cbf_p_slot;              // per p̃ coefficient, flattened (HOCLBF)
  std::vector<int> row_constraint;          // constraint id per row, −1 for atom definitions
  std::vector<std::string> constraint_names;
  std::vector<std::uint8_t> constraint_flag;
  // Pairs of constant orthant rows with a_j = −λ a_i (opposite bounds): their weights can be
  // traded off in a certificate without changing Aᵀz, see name_infeasibility().
  struct OppositePair {
    int i, j;
    double lambda;
  };
  std::vector<OppositePair> opposite_pairs;
  Eigen::VectorXd z_work;
  Eigen::VectorXd u_ref;

  std::vector<std::uint8_t> cbf_on;  // per CBF: its row is enforced
  std::unique_ptr<ReferenceSource> reference;
  Controller* self = nullptr;  // the owner, for the reference source (reset on moves)

  StepResult result;
  Eigen::VectorXd last_u;
  MessageBuffer message;

  void validate_specs();
  void check_relative_degrees(const Eigen::VectorXd& x_nominal);
  void build_program();
  void fail(StepStatus status);
  void fill_solution(const conic::Result& r);
  bool theorem1_check();
  void name_infeasibility(const conic::Result& r);
  void step(double t, const Eigen::VectorXd& x);
  void set_cbf_active(int k, bool active) noexcept;
};

// An inactive CBF's p̃ carry no reward (they are free in their bounds and do not pull the
// solution); the row itself is switched in step().
void Controller::Impl::set_cbf_active(int k, bool active) noexcept {
  const auto uk = static_cast<std::size_t>(k);
  cbf_on[uk] = active ? 1 : 0;
  if (settings.mode != Mode::Hoclbf) return;
  for (int j = 0; j < cbfs[uk].relative_degree; ++j)
    q(layout.p_offset + layout.cbf_p_offset[uk] + j) = active ? -p_reward[uk](j) : 0.0;
}

void Controller::Impl::validate_specs() {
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
    if (!finite(c.rate_reward)) throw SetupError(where + ": rate_reward is not finite");
    if (!finite(c.rate_fixed)) throw SetupError(where + ": rate_fixed is not finite");
    if (!finite(c.rate_min) || !finite(c.rate_max) || c.rate_min > c.rate_max)
      throw SetupError(where + ": rate_min = " + num(c.rate_min) + ", rate_max = " +
                       num(c.rate_max) + " must be finite with rate_min ≤ rate_max");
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
    const int m = c.relative_degree;
    auto expand = [&](double scalar, const std::vector<double>& v, const char* field) {
      if (!v.empty() && static_cast<int>(v.size()) != m)
        throw SetupError(where + ": " + field + " has size " + std::to_string(v.size()) +
                         ", expected relative_degree = " + std::to_string(m));
      Eigen::VectorXd out = Eigen::VectorXd::Constant(m, scalar);
      for (std::size_t j = 0; j < v.size(); ++j) out(static_cast<Eigen::Index>(j)) = v[j];
      for (int j = 0; j < m; ++j)
        if (!finite(out(j)))
          throw SetupError(where + ": " + field + "[" + std::to_string(j) + "] = " + num(out(j)) +
                           " is not finite");
      return out;
    };
    p_reward.push_back(expand(c.reward, c.reward_k, "reward_k"));
    p_min.push_back(expand(c.p_min, c.p_min_k, "p_min_k"));
    p_max.push_back(expand(c.p_max, c.p_max_k, "p_max_k"));
    p_fixed.push_back(expand(c.p_fixed, c.p_fixed_k, "p_fixed_k"));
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
  last_u = Eigen::VectorXd::Zero(m_u);
  if (s.fallback_input.size() != 0) {
    if (s.fallback_input.size() != m_u || !s.fallback_input.allFinite())
      throw SetupError("settings.fallback_input must be finite with size " + std::to_string(m_u));
    last_u = s.fallback_input;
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

void Controller::Impl::check_relative_degrees(const Eigen::VectorXd& x_nominal) {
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
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    // The CLF depends on s_d; a random s_d away from s(x) keeps ∇V ≠ 0 so the check bites.
    ClfShared& sh = *clf_shared[i];
    for (const Eigen::VectorXd& x : states) {
      clfs[i].group(x, s_now[i]);
      sh.s_d = s_now[i];
      for (int j = 0; j < sh.s_d.size(); ++j)
        sh.s_d(j) += (0.5 + spread) * (1.0 + std::abs(sh.s_d(j))) * U(gen);
      engine->check_relative_degree(clf_field[i], clfs[i].relative_degree, clfs[i].name,
                                    std::span<const Eigen::VectorXd>(&x, 1), tol);
    }
    sh.s_d = targets[i];
  }
  for (const CbfSpec& c : cbfs)
    engine->check_relative_degree(c.h, c.relative_degree, c.name, states, tol);
}

// Variables: [u | t (atoms) | δ (relaxed CLFs) | c (HOCLBF) | p̃ (HOCLBF)].
// Rows: nonnegative block [CLF | CBF | c bounds | p̃ bounds | input linear | t ≥ 0 for √],
// then second-order cones [input cones | atom cones]. See docs/control.md.
void Controller::Impl::build_program() {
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
    np += c.relative_degree;
  }
  if (opt) nv += np;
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
      for (int j = 0; j < cbfs[k].relative_degree; ++j)
        L.variable_names[L.p_offset + L.cbf_p_offset[k] + j] =
            "p[" + cbfs[k].name + "][" + std::to_string(j + 1) + "]";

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
      for (int j = 0; j < cbfs[k].relative_degree; ++j)
        entries.push_back({r, L.p_offset + L.cbf_p_offset[k] + j, 1.0});
  }
  if (opt) {
    for (std::size_t i = 0; i < clfs.size(); ++i) {
      const int id = new_constraint("c_bounds[" + clfs[i].name + "]");
      int r = new_row(constraint_names[id], id, clfs[i].rate_max);
      entries.push_back({r, L.c_index[i], 1.0});
      r = new_row(constraint_names[id], id, -clfs[i].rate_min);
      entries.push_back({r, L.c_index[i], -1.0});
    }
    for (std::size_t k = 0; k < cbfs.size(); ++k) {
      const int id = new_constraint("p_bounds[" + cbfs[k].name + "]");
      for (int j = 0; j < cbfs[k].relative_degree; ++j) {
        const int col = L.p_offset + L.cbf_p_offset[k] + j;
        int r = new_row(constraint_names[id], id, p_max[k](j));
        entries.push_back({r, col, 1.0});
        r = new_row(constraint_names[id], id, -p_min[k](j));
        entries.push_back({r, col, -1.0});
      }
    }
  }
  for (const LinearInputLimit& l : limits.linear) {
    const int r = new_row(l.name, new_constraint(l.name), l.b);
    for (int j = 0; j < m_u; ++j)
      if (l.a(j) != 0.0) entries.push_back({r, j, l.a(j)});
  }
  // Hypograph of √u_i: t ≥ 0 (exact: the best t = √u_i ≥ 0, docs/control.md).
  for (int j = 0; j < n_atoms; ++j)
    if (system.atoms()[j].kind == AtomKind::Sqrt) {
      const int r = new_row(system.atoms()[j].name + " hypograph", -1, 0.0);
      entries.push_back({r, m_u + j, -1.0});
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
  for (int j = 0; j < n_atoms; ++j) {
    const Atom& a = system.atoms()[j];
    const int t = m_u + j;
    if (a.kind == AtomKind::Norm) {
      // (t, u_S) ∈ SOC.
      int r = new_row(a.name + " epigraph", -1, 0.0);
      entries.push_back({r, t, -1.0});
      for (int i : a.inputs) {
        r = new_row(a.name + " epigraph", -1, 0.0);
        entries.push_back({r, i, -1.0});
      }
      cones.push_back({conic::ConeType::SecondOrder, 1 + static_cast<int>(a.inputs.size())});
    } else if (a.kind == AtomKind::Square) {
      // t ≥ u_i² ⇔ (t + 1, 2u_i, t − 1) ∈ SOC.
      const int i = a.inputs[0];
      int r = new_row(a.name + " epigraph", -1, 1.0);
      entries.push_back({r, t, -1.0});
      r = new_row(a.name + " epigraph", -1, 0.0);
      entries.push_back({r, i, -2.0});
      r = new_row(a.name + " epigraph", -1, -1.0);
      entries.push_back({r, t, -1.0});
      cones.push_back({conic::ConeType::SecondOrder, 3});
    } else {
      // t² ≤ u_i (with t ≥ 0 above) ⇔ (u_i + 1, 2t, u_i − 1) ∈ SOC; implies u_i ≥ 0.
      const int i = a.inputs[0];
      int r = new_row(a.name + " hypograph", -1, 1.0);
      entries.push_back({r, i, -1.0});
      r = new_row(a.name + " hypograph", -1, 0.0);
      entries.push_back({r, t, -2.0});
      r = new_row(a.name + " hypograph", -1, -1.0);
      entries.push_back({r, i, -1.0});
      cones.push_back({conic::ConeType::SecondOrder, 3});
    }
  }
  const int n_rows = row;
  constraint_flag.assign(constraint_names.size(), 0);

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
      for (int j = 0; j < cbfs[k].relative_degree; ++j)
        cbf_p_slot.push_back(slot(L.cbf_row[k], L.p_offset + L.cbf_p_offset[k] + j));
  }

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
  problem.P.resize(nv, nv);
  problem.P.setFromTriplets(ptrip.begin(), ptrip.end());
  problem.P.makeCompressed();
  q = Eigen::VectorXd::Zero(nv);
  if (settings.W.size() != 0) q.head(m_u) = -2.0 * settings.W * u_ref;
  if (opt) {
    for (std::size_t i = 0; i < clfs.size(); ++i) q(L.c_index[i]) = -clfs[i].rate_reward;
    for (std::size_t k = 0; k < cbfs.size(); ++k)
      for (int j = 0; j < cbfs[k].relative_degree; ++j)
        q(L.p_offset + L.cbf_p_offset[k] + j) = -p_reward[k](j);
  }
  problem.q = q;
  A_values = Eigen::Map<const Eigen::VectorXd>(problem.A.valuePtr(), problem.A.nonZeros());
  z_work = Eigen::VectorXd::Zero(n_rows);
  {
    // Constant orthant rows (bounds and input limits) come after the CLF and CBF rows.
    const Eigen::MatrixXd dense(problem.A);
    const int first = static_cast<int>(clfs.size() + cbfs.size());
    for (int i = first; i < n_nonneg; ++i)
      for (int j = i + 1; j < n_nonneg; ++j) {
        const double ni = dense.row(i).norm(), nj = dense.row(j).norm();
        if (ni == 0.0 || nj == 0.0) continue;
        if ((dense.row(i) / ni + dense.row(j) / nj).norm() <= 1e-12)
          opposite_pairs.push_back({i, j, ni / nj});
      }
  }
  b = problem.b;
  try {
    solver.setup(problem, settings.solver);
  } catch (const conic::InvalidProblem& e) {
    throw SetupError(std::string("controller program rejected by the conic solver: ") + e.what());
  }
}

// Failure: no NaN input ever; u falls back to the last solved input.
void Controller::Impl::fail(StepStatus status) {
  result.status = status;
  result.u = last_u;
  result.atoms.setConstant(kNaN);
  result.delta.setConstant(kNaN);
  result.c.setConstant(kNaN);
  result.p.setConstant(kNaN);
  result.clf_margin.setConstant(kNaN);
  result.cbf_margin.setConstant(kNaN);
  result.message = message.view();
}

// Theorem 1 (method.md §1) on every row: in a ≤ row a convex atom needs a coefficient ≥ 0
// and a concave one ≤ 0; CBF rows are ≥ rows, so the signs flip. Tiny wrong-sign values are
// round-off of a structural zero: set to 0 (the atom drops out of the row).
bool Controller::Impl::theorem1_check() {
  const double tol = settings.theorem1_tolerance;
  auto check_row = [&](LieDerivatives& d, bool geq_row, const std::string& row_name) {
    const double scale = 1.0 + d.a.cwiseAbs().maxCoeff();
    for (int j = 0; j < n_atoms; ++j) {
      double& coef = d.a(m_u + j);
      const Atom& atom = system.atoms()[j];
      // Required sign in the row as written (≤ for CLF, ≥ for CBF).
      const bool need_nonneg = is_convex(atom.kind) != geq_row;
      const bool wrong = need_nonneg ? coef < 0.0 : coef > 0.0;
      if (!wrong) continue;
      if (std::abs(coef) <= tol * scale) {
        coef = 0.0;
        continue;
      }
      message.clear();
      std::array<char, 256> buf{};
      std::snprintf(buf.data(), buf.size(),
                    "' %s atom '%s' has coefficient %.6g in a %s row (Theorem 1 needs %s)",
                    is_convex(atom.kind) ? "convex" : "concave", atom.name.c_str(), coef,
                    geq_row ? "≥" : "≤", need_nonneg ? "≥ 0" : "≤ 0");
      message.append("nonconvex: row '");
      message.append(row_name);
      message.append(buf.data());
      return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < clfs.size(); ++i)
    if (!check_row(clf_d[i], false, layout.row_names[layout.clf_row[i]])) return false;
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    if (cbf_on[k] && !check_row(cbf_d[k], true, layout.row_names[layout.cbf_row[k]]))
      return false;
  return true;
}

// Rows carrying certificate weight (|z_i| for orthant rows, ‖z_K‖ for a cone), mapped to
// constraint names; atom-definition rows are always satisfiable and are not named.
void Controller::Impl::name_infeasibility(const conic::Result& r) {
  message.clear();
  message.append("infeasible");
  if (r.z.size() != static_cast<Eigen::Index>(row_constraint.size())) return;
  std::fill(constraint_flag.begin(), constraint_flag.end(), 0);
  // An interior-point certificate is not sparse: opposite bounds (u ≥ lo, u ≤ hi) both carry
  // weight. Their combination has Aᵀ(z_i e_i + z_j e_j) = 0 and adds b_i z_i + b_j z_j ≥ 0,
  // so removing the common part keeps Aᵀz = 0 and bᵀz < 0: still a certificate, and it no
  // longer names the bound that plays no part in the conflict.
  z_work = r.z;
  for (const OppositePair& pr : opposite_pairs) {
    const double eps = std::min(z_work(pr.i), pr.lambda * z_work(pr.j));
    if (eps > 0.0) {
      z_work(pr.i) -= eps;
      z_work(pr.j) -= eps / pr.lambda;
    }
  }
  const double zmax = z_work.cwiseAbs().maxCoeff();
  if (!(zmax > 0.0)) return;
  const double thr = settings.certificate_threshold * zmax;
  int start = 0;
  for (const conic::Cone& c : problem.cones) {
    if (c.type == conic::ConeType::SecondOrder) {
      if (z_work.segment(start, c.dim).norm() > thr && row_constraint[start] >= 0)
        constraint_flag[row_constraint[start]] = 1;
    } else {
      for (int i = start; i < start + c.dim; ++i)
        if (std::abs(z_work(i)) > thr && row_constraint[i] >= 0)
          constraint_flag[row_constraint[i]] = 1;
    }
    start += c.dim;
  }
  bool first = true;
  for (std::size_t id = 0; id < constraint_flag.size(); ++id) {
    if (!constraint_flag[id]) continue;
    message.append(first ? ": " : " vs ");
    message.append(constraint_names[id]);
    first = false;
  }
}

void Controller::Impl::fill_solution(const conic::Result& r) {
  const ProgramLayout& L = layout;
  const bool opt = settings.mode == Mode::Hoclbf;
  result.u = r.x.segment(L.u_offset, m_u);
  result.atoms = r.x.segment(L.atom_offset, n_atoms);
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    result.delta(i) = L.delta_index[i] >= 0 ? r.x(L.delta_index[i]) : 0.0;
    result.c(i) = opt ? r.x(L.c_index[i]) : clfs[i].rate_fixed;
    result.clf_margin(i) = r.s(L.clf_row[i]);
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const int m = cbfs[k].relative_degree;
    const int off = L.cbf_p_offset[k];
    if (!cbf_on[k]) {
      result.p.segment(off, m).setConstant(kNaN);
      result.cbf_real_negative_roots[k] = 0;
      result.cbf_margin(k) = kNaN;
      continue;
    }
    for (int j = 0; j < m; ++j) result.p(off + j) = opt ? r.x(L.p_offset + off + j) : p_fixed[k](j);
    result.cbf_real_negative_roots[k] = real_negative_roots(result.p.data() + off, m) ? 1 : 0;
    result.cbf_margin(k) = r.s(L.cbf_row[k]);
  }
  last_u = result.u;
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
    ClfShared& sh = *clf_shared[i];
    planners[i].desired(t, s_now[i], targets[i], sh.s_d);
    result.desired.segment(L.clf_desired_offset[i], clfs[i].group_dim) = sh.s_d;
  }
  engine->set_state(x);
  bool finite = engine->drift().allFinite() && engine->input_matrix().allFinite();
  for (std::size_t i = 0; i < clfs.size() && finite; ++i) {
    engine->evaluate(clf_field[i], clf_d[i]);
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
      rhs -= clfs[i].rate_fixed * d.psi(0);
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
        for (int j = 1; j <= m; ++j) A_values(cbf_p_slot[pslot++]) = 0.0;
      b(L.cbf_row[k]) = 1.0;
      continue;
    }
    for (int j = 0; j < n_w; ++j) A_values(cbf_w_slot[k * n_w + j]) = -d.a(j);
    double rhs = d.a0;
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

Controller::Controller(System system, std::vector<ClfSpec> clfs, std::vector<CbfSpec> cbfs,
                       InputLimits limits, ControllerSettings settings,
                       const Eigen::VectorXd& x_nominal)
    : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.system = std::move(system);
  I.clfs = std::move(clfs);
  I.cbfs = std::move(cbfs);
  I.limits = std::move(limits);
  I.settings = std::move(settings);
  I.n = I.system.state_dim();
  I.m_u = I.system.input_dim();
  I.n_atoms = I.system.atom_count();
  I.n_w = I.system.augmented_input_dim();
  if (I.n < 1) throw SetupError("controller: the system is empty (state_dim 0)");
  I.validate_specs();
  I.engine = std::make_unique<LieDerivativeEngine>(I.system);
  for (const ClfSpec& c : I.clfs) {
    auto sh = std::make_shared<ClfShared>();
    sh->group = c.group;
    sh->scale = c.scale;
    sh->s_d = c.target;
    detail::for_each(sh->ws, [&](auto& v, auto) {
      v.resize(c.group_dim);
      v.setZero();
    });
    I.clf_field.push_back(make_clf_field(sh));
    I.clf_shared.push_back(std::move(sh));
    I.clf_d.emplace_back(c.relative_degree, I.n_w);
    I.planners.emplace_back(c.group_dim, c.gains, c.quaternion);
    I.targets.push_back(c.target);
    I.s_now.push_back(Eigen::VectorXd::Zero(c.group_dim));
  }
  for (const CbfSpec& c : I.cbfs) I.cbf_d.emplace_back(c.relative_degree, I.n_w);
  I.check_relative_degrees(x_nominal);
  I.build_program();
  I.self = this;
  I.cbf_on.assign(I.cbfs.size(), 1);
  for (std::size_t k = 0; k < I.cbfs.size(); ++k)
    if (!I.cbfs[k].active) I.set_cbf_active(static_cast<int>(k), false);
  const std::size_t nc = I.clfs.size(), nk = I.cbfs.size();
  StepResult& r = I.result;
  r.u = I.last_u;
  r.atoms = Eigen::VectorXd::Constant(I.n_atoms, kNaN);
  r.delta = Eigen::VectorXd::Constant(nc, kNaN);
  r.c = Eigen::VectorXd::Constant(nc, kNaN);
  int np = 0, nd = 0;
  for (const CbfSpec& c : I.cbfs) np += c.relative_degree;
  for (const ClfSpec& c : I.clfs) nd += c.group_dim;
  r.p = Eigen::VectorXd::Constant(np, kNaN);
  r.clf_value = Eigen::VectorXd::Constant(nc, kNaN);
  r.clf_margin = Eigen::VectorXd::Constant(nc, kNaN);
  r.cbf_value = Eigen::VectorXd::Constant(nk, kNaN);
  r.cbf_margin = Eigen::VectorXd::Constant(nk, kNaN);
  r.desired = Eigen::VectorXd::Constant(nd, kNaN);
  r.cbf_real_negative_roots.assign(nk, 0);
  I.message.clear();
  r.message = I.message.view();
}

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

}  // namespace hoclbf::control
