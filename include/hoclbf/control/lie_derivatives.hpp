// hoclbf::control::LieDerivativeEngine — every Lie derivative of a CLF/CBF up to its relative
// degree by nested forward-mode AD, no hand derivation (docs/method.md §2–§3, docs/control.md).
//
// For a function h of relative degree m along ẋ = f(x) + B(x) w:
//   ψ_k = L_f^k h  (k < m)   by k nested directional derivatives along f (Dual^k),
//   h⁽ᵐ⁾ = a₀ + aᵀw,  a₀ = ∇ψ_{m−1}·f,  a_j = ∇ψ_{m−1}·B_{:,j}   (one more dual level, one
//   direction per column of [f B]: 1 + m_u + atoms directions instead of n gradient ones).
//
// Usage:
//   LieDerivativeEngine eng(sys);                       // allocates all dual workspaces
//   eng.check_relative_degree(h, 2, "wall", states);    // setup: throws SetupError
//   LieDerivatives d(2, sys.augmented_input_dim());
//   eng.set_state(x);                                   // f(x), B(x) once per step
//   eng.evaluate(h, d);                                 // allocation-free
//   // d.psi(0) = h, d.psi(1) = ḣ (input-free), ḧ = d.a0 + d.a·w
#pragma once

#include <Eigen/Core>
#include <span>
#include <string_view>
#include <tuple>
#include <vector>

#include "hoclbf/control/system.hpp"

namespace hoclbf::control {

/// Derivatives of one function at one state (see the header note).
struct LieDerivatives {
  LieDerivatives() = default;
  LieDerivatives(int relative_degree, int augmented_input_dim)
      : relative_degree(relative_degree),
        psi(Eigen::VectorXd::Zero(relative_degree)),
        a(Eigen::VectorXd::Zero(augmented_input_dim)) {}

  int relative_degree = 0;
  Eigen::VectorXd psi;  ///< ψ_0 … ψ_{m−1}: h, ḣ, …, h⁽ᵐ⁻¹⁾ (independent of the input)
  double a0 = 0.0;    ///< input-free part of h⁽ᵐ⁾
  Eigen::VectorXd a;  ///< coefficients of w = (u, atoms) in h⁽ᵐ⁾

  /// True when every entry is finite.
  bool finite() const;
};

class LieDerivativeEngine {
 public:
  LieDerivativeEngine() = default;
  explicit LieDerivativeEngine(const System& system);

  /// Evaluates f(x) and B(x) once; following evaluate() calls refer to this state.
  void set_state(const Eigen::VectorXd& x) noexcept;
  const Eigen::VectorXd& drift() const { return f0_; }
  const Eigen::MatrixXd& input_matrix() const { return B0_; }

  /// Fills out (sized by LieDerivatives(m, n_w)) at the state of the last set_state().
  void evaluate(const ScalarField& h, LieDerivatives& out) noexcept;

  /// ψ_k(x) = L_f^k h(x), 0 ≤ k ≤ kMaxRelativeDegree − 1.
  double psi(const ScalarField& h, int k, const Eigen::VectorXd& x) noexcept;
  /// ∇ψ_k(x) by n forward-mode directions, 0 ≤ k ≤ kMaxRelativeDegree − 1.
  void gradient(const ScalarField& h, int k, const Eigen::VectorXd& x,
                Eigen::VectorXd& grad) noexcept;

  /// Setup check: at each state, the w-coefficients Bᵀ∇ψ_{k−1} of ψ_k must vanish for every
  /// k < m (relative to ‖∇ψ_{k−1}‖‖B_j‖), and the derivatives must be finite. Throws
  /// SetupError "relative degree of <name> is lower than declared …" otherwise.
  void check_relative_degree(const ScalarField& h, int relative_degree, std::string_view name,
                             std::span<const Eigen::VectorXd> states, double tolerance);

  /// Setup: the relative degree of h at x, i.e. the smallest k in [from, kMaxRelativeDegree]
  /// whose derivative h⁽ᵏ⁾ has a w-coefficient Bᵀ∇ψ_{k−1} above tolerance·‖∇ψ_{k−1}‖‖B_j‖ (and
  /// 1e-14); kMaxRelativeDegree + 1 when the input appears in none of them. `from` > 1 skips
  /// orders already known to be input-free (check_relative_degree). Allocates.
  int detect_relative_degree(const ScalarField& h, const Eigen::VectorXd& x, double tolerance,
                             int from = 1);

  const System& system() const { return *system_; }

 private:
  template <int K, class S>
  S psi_impl(const ScalarField& h, const VecX<S>& x) noexcept;
  template <class S>
  S dispatch(const ScalarField& h, int k, const VecX<S>& x) noexcept;

  const System* system_ = nullptr;
  Eigen::VectorXd f0_;
  Eigen::MatrixXd B0_;
  Eigen::VectorXd x0_;
  // F[k]: drift at Scalar<k>; Y[k]: the lifted point x + ε F at Scalar<k>.
  detail::PerScalar<VecX> F_;
  detail::PerScalar<VecX> Y_;
  // Relative degree 2 (the common case: position, attitude, glide slope): the twice-lifted
  // points (x + ε₁v) + ε₂ f(x + ε₁v) for the seeds v = f, B_{:,0}, … do not depend on h, so they
  // are built once per state (on the first evaluate() after set_state()) and shared by every
  // function instead of re-evaluating the dual drift 1 + n_w times per function.
  using Dual2 = math::Dual<math::Dual<double>>;
  std::vector<VecX<Dual2>> lifted2_;
  bool lifted2_ready_ = false;
  void build_lifted2() noexcept;
};

}  // namespace hoclbf::control
