// Internal: the data of a control::Program and the workspace of a control::Controller,
// shared by program.cpp (validation, relative degrees, program builder), controller.cpp (the
// step) and controller_diagnostics.cpp (Theorem 1, infeasibility names, results).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/control/lie_derivatives.hpp"
#include "hoclbf/control/program.hpp"

namespace hoclbf::control {

namespace detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string num(double v) {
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

inline ScalarField make_clf_field(const std::shared_ptr<ClfShared>& sh) {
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

// Relative size of the coefficient perturbation the real-negative-roots check tolerates: a
// polynomial within it of one with real negative roots passes. The documented boundaries (a
// double root, p̃₁² = 4p̃₂; (s + λ)^m) are then accepted although rounding p̃ from decimal text
// or from e_j(p) leaves a discriminant of −1e-15 or a companion eigenvalue with a tiny
// imaginary part. Far above rounding (1e-16), far below any coefficient choice that matters.
inline constexpr double kClassKRootTolerance = 1e-12;

// True when s^m + p̃₁s^{m−1} + … + p̃ₘ has only real negative roots (method.md §3), up to
// kClassKRootTolerance (docs/control.md §The program).
inline bool real_negative_roots(const double* p, int m) {
  for (int i = 0; i < m; ++i)
    if (!(p[i] > 0.0)) return false;  // Descartes: real negative roots need all p̃ > 0
  if (m == 1) return true;
  if (m == 2) {
    const double a = p[0] * p[0], b = 4.0 * p[1];
    return a - b >= -kClassKRootTolerance * (a + b);
  }
  // A root of multiplicity k moves by ~δ^(1/k) under a relative perturbation δ, so a repeated
  // real root comes out of the eigenvalue solver with an imaginary part up to ~δ^(1/m).
  const double imag_tol = std::pow(kClassKRootTolerance, 1.0 / m);
  auto check = [&](auto companion) {
    using M = decltype(companion);
    companion.setZero();
    for (int i = 0; i + 1 < m; ++i) companion(i + 1, i) = 1.0;
    for (int i = 0; i < m; ++i) companion(i, m - 1) = -p[m - 1 - i];
    Eigen::EigenSolver<M> es(companion, false);
    if (es.info() != Eigen::Success) return false;
    for (int i = 0; i < m; ++i) {
      const auto l = es.eigenvalues()(i);
      if (std::abs(l.imag()) > imag_tol * (1.0 + std::abs(l)) || l.real() >= 0.0) return false;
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

}  // namespace detail

struct Program::Data {
  System system;
  std::vector<ClfSpec> clfs;
  std::vector<CbfSpec> cbfs;
  InputLimits limits;
  ControllerSettings settings;
  ProgramLayout layout;
  int n = 0, m_u = 0, n_atoms = 0, n_w = 0;
  // Expanded class-K bounds, rewards and fixed values per CBF (size = relative degree).
  std::vector<Eigen::VectorXd> p_min, p_max, p_fixed, p_reward;
  Eigen::VectorXd u_ref;       // initial tracking reference (settings.u_ref or 0)
  Eigen::VectorXd fallback_u;  // u before any solved step (settings.fallback_input or 0)

  // The program as set up, and the slots of the state-dependent entries in A's CSC values.
  conic::Problem problem;
  std::vector<int> clf_w_slot, cbf_w_slot;  // [row][j] flattened, n_w per row
  std::vector<int> clf_c_slot;              // per CLF (HOCLBF)
  std::vector<int> cbf_p_slot;              // per p̃ coefficient, flattened (HOCLBF)
  std::vector<int> invariance_p_slot;  // per CBF: slot of p̃₁ in its invariance row, or −1
  std::vector<int> row_constraint;     // constraint id per row, −1 for atom definitions
  std::vector<std::string> constraint_names;
  // Pairs of constant orthant rows with a_j = −λ a_i (opposite bounds): their weights can be
  // traded off in a certificate without changing Aᵀz, see name_infeasibility().
  struct OppositePair {
    int i, j;
    double lambda;
  };
  std::vector<OppositePair> opposite_pairs;

  void validate_specs();
  void check_relative_degrees(const Eigen::VectorXd& x_nominal) const;
  void build_program();
};

/// The CLF fields of one workspace: V = scale‖s(x) − s_d‖² with this workspace's s_d.
struct ClfRuntime {
  std::vector<std::shared_ptr<detail::ClfShared>> shared;
  std::vector<ScalarField> field;
  ClfRuntime(const std::vector<ClfSpec>& clfs);
};

struct Controller::Impl {
  std::shared_ptr<const Program> program;
  // The program's data under the names the step uses (read-only; shared by workspaces).
  const Program::Data& P;
  const System& system;
  const std::vector<ClfSpec>& clfs;
  const std::vector<CbfSpec>& cbfs;
  const ControllerSettings& settings;
  const ProgramLayout& layout;
  const int n, m_u, n_atoms, n_w;
  const std::vector<Eigen::VectorXd>&p_min, &p_max, &p_fixed, &p_reward;
  const conic::Problem& problem;
  const std::vector<int>&clf_w_slot, &cbf_w_slot, &clf_c_slot, &cbf_p_slot, &row_constraint,
      &invariance_p_slot;
  const std::vector<std::string>& constraint_names;
  const std::vector<Program::Data::OppositePair>& opposite_pairs;

  std::unique_ptr<LieDerivativeEngine> engine;  // points at the program's system
  ClfRuntime clf_runtime;
  std::vector<LieDerivatives> clf_d;
  std::vector<PidPlanner> planners;
  std::vector<Eigen::VectorXd> targets, s_now;
  std::vector<LieDerivatives> cbf_d;

  conic::Solver solver;
  Eigen::VectorXd A_values, b, q;
  std::vector<std::uint8_t> constraint_flag;
  Eigen::VectorXd z_work;
  Eigen::VectorXd u_ref;

  std::vector<std::uint8_t> cbf_on;  // per CBF: its row is enforced
  std::unique_ptr<ReferenceSource> reference;
  Controller* self = nullptr;  // the owner, for the reference source (reset on moves)

  StepResult result;
  Eigen::VectorXd last_u;
  detail::MessageBuffer message;

  explicit Impl(std::shared_ptr<const Program> p);
  void fail(StepStatus status);
  void fill_solution(const conic::Result& r);
  bool theorem1_check();
  void name_infeasibility(const conic::Result& r);
  void step(double t, const Eigen::VectorXd& x);
  void set_cbf_active(int k, bool active) noexcept;
};

}  // namespace hoclbf::control
