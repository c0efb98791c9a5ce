// hoclbf::control — the specs of a controller (docs/control.md): CLFs/HOCLFs, CBFs/HOCBFs,
// input limits, settings, and what a step reports (StepResult, ProgramLayout). Plain values;
// Program::build validates them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "hoclbf/control/planner.hpp"
#include "hoclbf/control/system.hpp"
#include "hoclbf/math/autodiff.hpp"

namespace hoclbf::control {

/// HOCLBF: rates c and class-K coefficients p are decision variables in [min, max].
/// Base: the paper's baseline CLF-CBF, c and p fixed to their *_fixed values (they are not
/// variables at all; their terms move to the constant side of each row).
enum class Mode { Hoclbf, Base };
std::string_view to_string(Mode m);

enum class StepStatus {
  Solved,           ///< solver converged to full accuracy
  ReducedAccuracy,  ///< solver accepted its reduced tolerances (conic AlmostSolved)
  Infeasible,       ///< primal infeasibility certificate; message names the conflict
  Nonconvex,        ///< Theorem 1 fails at this state; message names row and atom; not solved
  SolverFailed,     ///< iteration/time limit, numerical error, unboundedness
  InvalidState,     ///< wrong size or non-finite state, or non-finite derivatives
};
std::string_view to_string(StepStatus s);
/// Solved or ReducedAccuracy: u is the program's solution.
constexpr bool is_solved(StepStatus s) {
  return s == StepStatus::Solved || s == StepStatus::ReducedAccuracy;
}

/// One CLF on a state group s(x) ∈ ℝ^group_dim: V = scale·‖s(x) − s_d‖² (method.md §2 uses
/// scale ½), with s_d from the PID planner toward `target` each step. Row (relative degree m):
///   V⁽ᵐ⁾ + V⁽ᵐ⁻¹⁾ + … + V̇ + c V ≤ δ     (all derivative coefficients 1; m = 1: V̇ + cV ≤ δ)
struct ClfSpec {
  std::string name{};
  int relative_degree = 1;
  int group_dim = 0;
  VectorField group{};        ///< s(x), written into a presized VecX<S> of group_dim
  Eigen::VectorXd target{};   ///< s_f (group_dim); empty → zero
  double scale = 0.5;         ///< V = scale‖s − s_d‖²
  bool quaternion = false;    ///< planner renormalises s_d and picks s_dᵀs ≥ 0
  PidGains gains{};           ///< planner gains (default s_d = s_f)
  bool relaxed = true;        ///< false: hard row, δ ≡ 0 (no δ variable)
  double delta_weight = 1.0;  ///< Q_i in δᵀQδ
  /// HOCLBF mode: the rate c is a decision variable in [rate_min, rate_max] with the reward
  /// −R c in the objective.
  struct Hoclbf {
    double rate_reward = 1.0;  ///< R_i
    double rate_min = 0.01;
    double rate_max = 10.0;
  } hoclbf{};
  /// Base mode (the paper's baseline CLF-CBF): c is fixed.
  struct Base {
    double rate_fixed = 1.0;
  } base{};
};

/// An extended class-K function α: ℝ → ℝ (α(0) = 0, strictly increasing), written once over
/// the scalar type like a ScalarField — `ClassK([](const auto& h) { return …; })` with h a
/// double or a math::Dual<double> — so its slope α'(h) comes from forward-mode AD. Calls
/// never allocate (the callable is type-erased once, at construction).
class ClassK {
 public:
  ClassK() = default;
  template <class F>
  requires(!std::is_same_v<std::remove_cvref_t<F>, ClassK>) explicit ClassK(F f)
      : fn_([f = std::move(f)](const math::Dual<double>& h) { return math::Dual<double>(f(h)); }) {}
  /// α(h) into value, α'(h) into slope.
  void evaluate(double h, double& value, double& slope) const {
    const math::Dual<double> a = fn_(math::Dual<double>(h, 1.0));
    value = a.v;
    slope = a.d;
  }
  explicit operator bool() const { return static_cast<bool>(fn_); }

 private:
  std::function<math::Dual<double>(const math::Dual<double>&)> fn_;
};

/// The braking class-K function of docs/method.md §3 (nonlinear first class-K function):
///   α(h) = √(2ā)·h/√(h + h₀) for h ≥ 0, with h₀ = 2ā/λ₀²;  α(h) = λ₀h for h < 0.
/// α'(0) = λ₀ (linear near the boundary), α(h) → √(2āh) far from it, and
/// α·α' = ā(h² + 2hh₀)/(h + h₀)² ≤ ā: on the boundary ψ₁ = ḣ + α(h) = 0 of its invariant set the
/// row ψ̇₁ + p̃₁ψ₁ ≥ 0 asks for ḧ ≥ α(h)α'(h) ≤ ā, the braking "acceleration" of h (where the
/// linear ψ₁ = ḣ + λ₁h asks for ḧ ≥ ḣ²/h, twice the exact braking requirement ḣ²/(2h)).
/// braking = ā > 0, linear_rate = λ₀ > 0 (SetupError otherwise).
ClassK braking_class_k(double braking, double linear_rate);

/// One CBF h(x) ≥ 0 of relative degree m. With the re-parametrised class-K coefficients
/// p̃ = (p̃₁ … p̃ₘ) (elementary symmetric polynomials of the paper's p₁ … pₘ, method.md §3):
///   h⁽ᵐ⁾ + p̃₁ h⁽ᵐ⁻¹⁾ + … + p̃ₘ h ≥ 0       (m = 1: ḣ + p̃₁h; m = 2: ḧ + p̃₁ḣ + p̃₂h)
struct CbfSpec {
  std::string name{};
  int relative_degree = 1;
  ScalarField h{};
  /// HOCLBF mode: p̃ are decision variables in [p_min, p_max] with the reward −Pᵀp̃; p_max
  /// is the safety knob (docs/control.md). The scalars apply to every coefficient, the *_k
  /// vectors (size m) override them.
  struct Hoclbf {
    double reward = 1.0;  ///< P_k
    double p_min = 0.1;
    double p_max = 10.0;
    std::vector<double> reward_k{}, p_min_k{}, p_max_k{};
    /// Relative degree 2 only: also the row ḣ + (p̃₁/2)·h ≥ 0, which keeps the state inside
    /// the invariant set of the p̃ chosen at this step (docs/control.md §Invariance row).
    /// Without it the program may pick a p̃ whose first intermediate barrier ḣ + λ₁h is
    /// already negative, and h then crosses 0 although every step is feasible.
    bool invariance_row = false;
  } hoclbf{};
  /// Base mode: p̃ fixed.
  struct Base {
    double p_fixed = 1.0;
    std::vector<double> p_fixed_k{};
  } base{};
  /// Relative degree 2 only (optional): a nonlinear first class-K function α₁ (docs/method.md
  /// §3). The row is then ψ̇₁ + p̃₁ψ₁ ≥ 0 with ψ₁ = ḣ + α₁(h), i.e.
  ///   ḧ + α₁'(h)ḣ + p̃₁(ḣ + α₁(h)) ≥ 0,
  /// with ONE class-K coefficient p̃₁ (class_k_count() = 1; p_min_k etc. have size 1). Its
  /// invariant set {h ≥ 0, ψ₁ ≥ 0} does not depend on p̃₁; invariance_row then adds the row
  /// ψ₁ ≥ 0 (the state is in that set), so a state outside it is an infeasible step rather
  /// than a feasible one from which h may still cross 0.
  ClassK alpha1{};
  /// With alpha1 only (optional): a nonlinear second class-K function α₂ (docs/method.md
  /// §3.1). The row is then ψ̇₁ + p̃₁α₂(ψ₁) ≥ 0; unset: α₂(ψ) = ψ. The invariant set
  /// {h ≥ 0, ψ₁ ≥ 0} is the same for every α₂ and p̃₁ ≥ 0 (α₂(0) = 0, increasing).
  ClassK alpha2{};
  /// Optional robust margin μ(x) ≥ 0 on the highest-order row, which becomes ψ_m ≥ μ(x)
  /// (e.g. ψ̇₁ + p̃₁ψ₁ ≥ μ with alpha1): the row holds for the true system whenever the
  /// part of ψ_m the model does not have is ≥ −μ(x) (a robust CBF in the form of Jankovic
  /// 2018, docs/method.md §3.2). Evaluated at the step's state; unset: μ = 0. The invariance
  /// row is not tightened.
  std::function<double(const Eigen::VectorXd&)> margin{};
  bool active = true;  ///< initial state of the row (Controller::set_cbf_active)
  /// > 0: the row is softened by a slack σ ≥ 0, h⁽ᵐ⁾ + … + p̃ₘh + σ ≥ 0, with the cost
  /// slack_weight·σ² (a fallback program's minimal relaxation, docs/control.md §Fallback
  /// programs); 0 (default): a hard row with no slack variable.
  double slack_weight = 0.0;
};

/// Number of class-K coefficients p̃ of a CBF in the program: relative_degree, or 1 with a
/// nonlinear first class-K function (alpha1).
inline int class_k_count(const CbfSpec& c) {
  return c.alpha1 && c.relative_degree == 2 ? 1 : c.relative_degree;
}

/// a u ≤ b; an `a` shorter than m_u is zero-padded.
struct LinearInputLimit {
  std::string name;
  Eigen::RowVectorXd a;
  double b = 0.0;
};
/// ‖G u + g‖ ≤ c u + d (a second-order cone on affine functions of u).
struct ConeInputLimit {
  std::string name;
  Eigen::MatrixXd G;
  Eigen::VectorXd g;
  Eigen::RowVectorXd c;
  double d = 0.0;
};
struct InputLimits {
  std::vector<LinearInputLimit> linear;
  std::vector<ConeInputLimit> cones;
  /// lo ≤ u_i ≤ hi as rows "<name>_min"/"<name>_max" (name default "u<i>"); ±inf skipped.
  InputLimits& box(int i, double lo, double hi, std::string name = {});
};

struct ControllerSettings {
  Mode mode = Mode::Hoclbf;
  Eigen::MatrixXd H;      ///< uᵀHu weight (m_u × m_u, symmetric PSD); empty → identity
  Eigen::MatrixXd W;      ///< tracking ‖u − u_ref‖²_W; empty → no tracking term
  Eigen::VectorXd u_ref;  ///< initial u_ref (set_reference_input changes it); empty → 0
  Eigen::VectorXd fallback_input;  ///< u when a step fails before any success; empty → 0
  conic::Settings solver;
  /// Theorem 1: an atom coefficient of the wrong sign larger than
  /// theorem1_tolerance·(1 + max|a|) is `nonconvex`; smaller ones are treated as 0.
  double theorem1_tolerance = 1e-9;
  /// Relative-degree check: |Bᵀ∇ψ_k| ≤ tol·‖∇ψ_k‖‖B_j‖ below the declared degree.
  double relative_degree_tolerance = 1e-8;
  int relative_degree_samples = 4;      ///< random states besides x_nominal
  double relative_degree_spread = 0.1;  ///< x_i ± spread·(1 + |x_i|), uniform
  unsigned relative_degree_seed = 1;
  /// Rows whose certificate weight |z_i| exceeds this fraction of max|z| are named in an
  /// infeasibility message.
  double certificate_threshold = 1e-3;
};

/// Written by every step (preallocated; vectors keep their sizes).
struct StepResult {
  StepStatus status = StepStatus::SolverFailed;
  conic::Status solver_status = conic::Status::Unsolved;
  Eigen::VectorXd u;           ///< applied input: the solution, or the last solved u on failure
  Eigen::VectorXd atoms;       ///< epigraph/hypograph variables t (solution)
  Eigen::VectorXd delta;       ///< per CLF (0 for hard CLFs)
  Eigen::VectorXd c;           ///< per CLF (the fixed values in Base mode)
  Eigen::VectorXd p;           ///< all CBFs' p̃, concatenated in CBF order (cbf_p_offset)
  Eigen::VectorXd clf_value;   ///< V_i(x)
  Eigen::VectorXd clf_margin;  ///< slack of the CLF row: δ − (V⁽ᵐ⁾ + … + cV) ≥ 0
  Eigen::VectorXd cbf_value;   ///< h_k(x)
  Eigen::VectorXd cbf_margin;  ///< slack of the CBF row: ψ_m ≥ 0
  /// Per CBF: the largest relaxation σ of its rows (0 for hard rows; NaN on failure).
  Eigen::VectorXd cbf_slack;
  Eigen::VectorXd desired;  ///< planner s_d of all CLFs, concatenated (clf_desired_offset)
  /// Per CBF: 1 when s^m + p̃₁s^{m−1} + … + p̃ₘ has only real negative roots (the invariance
  /// argument of method.md §3 needs it; the program does not enforce it).
  std::vector<std::uint8_t> cbf_real_negative_roots;
  int iterations = 0;
  double solve_time_s = 0.0;  ///< solver time
  double objective = 0.0;
  std::string_view message;  ///< e.g. "infeasible: wall HOCBF vs u0_min"; empty on success
};

/// Where each decision variable and row lives in the conic Problem (for dumps / logs).
struct ProgramLayout {
  int u_offset = 0, atom_offset = 0, delta_offset = 0, c_offset = 0, p_offset = 0, slack_offset = 0;
  int variable_count = 0;
  std::vector<int> delta_index;             ///< per CLF: variable index of δ, −1 for a hard CLF
  std::vector<int> c_index;                 ///< per CLF: variable index of c, −1 in Base mode
  std::vector<int> cbf_p_offset;            ///< per CBF: first index in StepResult::p
  std::vector<int> slack_index;             ///< per CBF: variable index of σ, −1 for a hard row
  std::vector<int> invariance_slack_index;  ///< per CBF: σ of its invariance row, or −1
  std::vector<int> clf_desired_offset;      ///< per CLF: first index in StepResult::desired
  std::vector<int> clf_row, cbf_row;        ///< row of each CLF/CBF in A
  std::vector<int> invariance_row;          ///< per CBF: row of its invariance row, −1 for none
  std::vector<std::string> row_names;       ///< per row of A
  std::vector<std::string> variable_names;
};

}  // namespace hoclbf::control
