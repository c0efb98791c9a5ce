// Nested forward-mode Lie derivatives (docs/method.md §2–§3; design note in docs/control.md).
#include "hoclbf/control/lie_derivatives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace hoclbf::control {

using math::Dual;

bool LieDerivatives::finite() const {
  return psi.allFinite() && std::isfinite(a0) && a.allFinite();
}

LieDerivativeEngine::LieDerivativeEngine(const System& system) : system_(&system) {
  const int n = system.state_dim();
  f0_ = Eigen::VectorXd::Zero(n);
  B0_ = Eigen::MatrixXd::Zero(n, system.augmented_input_dim());
  x0_ = Eigen::VectorXd::Zero(n);
  detail::for_each(F_, [n](auto& v, auto) {
    v.resize(n);
    v.setZero();
  });
  detail::for_each(Y_, [n](auto& v, auto) {
    v.resize(n);
    v.setZero();
  });
  lifted2_.assign(1 + system.augmented_input_dim(), VecX<Dual2>::Zero(n));
}

// ψ_K at scalar S: ψ_0 = h; ψ_K(x) = d/dε ψ_{K−1}(x + ε f(x)) — the drift is evaluated at
// the lifted point inside ψ_{K−1}, so the nesting differentiates f as well (L_f^K h). The
// input-dependent part is zero below the relative degree, so w = 0 here is exact.
template <int K, class S>
S LieDerivativeEngine::psi_impl(const ScalarField& h, const VecX<S>& x) noexcept {
  if constexpr (K == 0) {
    return h(x);
  } else if constexpr (math::dual_depth_v<S> + K > kMaxRelativeDegree) {
    return S(std::numeric_limits<double>::quiet_NaN());  // unreachable: guarded by dispatch
  } else {
    using T = Dual<S>;
    VecX<S>& F = std::get<VecX<S>>(F_);
    system_->drift(x, F);
    VecX<T>& y = std::get<VecX<T>>(Y_);
    for (Eigen::Index i = 0; i < x.size(); ++i) y(i) = T(x(i), F(i));
    return psi_impl<K - 1, T>(h, y).d;
  }
}

template <class S>
S LieDerivativeEngine::dispatch(const ScalarField& h, int k, const VecX<S>& x) noexcept {
  switch (k) {
    case 0:
      return psi_impl<0, S>(h, x);
    case 1:
      return psi_impl<1, S>(h, x);
    case 2:
      return psi_impl<2, S>(h, x);
    case 3:
      return psi_impl<3, S>(h, x);
    default:
      return S(std::numeric_limits<double>::quiet_NaN());
  }
}
static_assert(kMaxRelativeDegree == 4, "dispatch() lists ψ_0…ψ_3 explicitly");

void LieDerivativeEngine::set_state(const Eigen::VectorXd& x) noexcept {
  x0_ = x;
  system_->drift(x0_, f0_);
  B0_.setZero();
  system_->input_matrix(x0_, B0_);
  lifted2_ready_ = false;
}

// The same operations as psi_impl<1, Dual<double>> up to the call of h, for each seed.
void LieDerivativeEngine::build_lifted2() noexcept {
  using D = Dual<double>;
  VecX<D>& y = std::get<VecX<D>>(Y_);
  VecX<D>& F = std::get<VecX<D>>(F_);
  const Eigen::Index n = x0_.size();
  for (std::size_t c = 0; c < lifted2_.size(); ++c) {
    for (Eigen::Index i = 0; i < n; ++i) y(i) = D(x0_(i), c == 0 ? f0_(i) : B0_(i, c - 1));
    system_->drift(y, F);
    VecX<Dual2>& z = lifted2_[c];
    for (Eigen::Index i = 0; i < n; ++i) z(i) = Dual2(y(i), F(i));
  }
  lifted2_ready_ = true;
}

void LieDerivativeEngine::evaluate(const ScalarField& h, LieDerivatives& out) noexcept {
  const int m = out.relative_degree;
  for (int k = 0; k + 1 < m; ++k) out.psi(k) = dispatch<double>(h, k, x0_);
  if (m == 2) {
    if (!lifted2_ready_) build_lifted2();
    const Dual<double> top = h(lifted2_[0]).d;
    out.psi(1) = top.v;
    out.a0 = top.d;
    for (Eigen::Index j = 0; j < B0_.cols(); ++j) out.a(j) = h(lifted2_[1 + j]).d.d;
    return;
  }
  // One dual level above ψ_{m−1}: value ψ_{m−1}, tangent ∇ψ_{m−1}·v for v = f, B_{:,j}.
  using D = Dual<double>;
  VecX<D>& y = std::get<VecX<D>>(Y_);
  const Eigen::Index n = x0_.size();
  for (Eigen::Index i = 0; i < n; ++i) y(i) = D(x0_(i), f0_(i));
  const D top = dispatch<D>(h, m - 1, y);
  out.psi(m - 1) = top.v;
  out.a0 = top.d;
  for (Eigen::Index j = 0; j < B0_.cols(); ++j) {
    for (Eigen::Index i = 0; i < n; ++i) y(i) = D(x0_(i), B0_(i, j));
    out.a(j) = dispatch<D>(h, m - 1, y).d;
  }
}

double LieDerivativeEngine::psi(const ScalarField& h, int k, const Eigen::VectorXd& x) noexcept {
  return dispatch<double>(h, k, x);
}

void LieDerivativeEngine::gradient(const ScalarField& h, int k, const Eigen::VectorXd& x,
                                   Eigen::VectorXd& grad) noexcept {
  using D = Dual<double>;
  VecX<D>& y = std::get<VecX<D>>(Y_);
  const Eigen::Index n = x.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) y(i) = D(x(i), i == j ? 1.0 : 0.0);
    grad(j) = dispatch<D>(h, k, y).d;
  }
}

void LieDerivativeEngine::check_relative_degree(const ScalarField& h, int relative_degree,
                                                std::string_view name,
                                                std::span<const Eigen::VectorXd> states,
                                                double tolerance) {
  const System& sys = *system_;
  const std::string who(name);
  if (relative_degree < 1 || relative_degree > kMaxRelativeDegree)
    throw SetupError("relative degree of " + who + " must be in [1, " +
                     std::to_string(kMaxRelativeDegree) + "], got " +
                     std::to_string(relative_degree));
  const int n = sys.state_dim();
  Eigen::VectorXd grad(n);
  Eigen::MatrixXd B(n, sys.augmented_input_dim());
  LieDerivatives d(relative_degree, sys.augmented_input_dim());
  for (std::size_t s = 0; s < states.size(); ++s) {
    const Eigen::VectorXd& x = states[s];
    if (x.size() != n)
      throw SetupError("relative-degree check of " + who + ": sample state " + std::to_string(s) +
                       " has size " + std::to_string(x.size()) + ", expected " + std::to_string(n));
    B.setZero();
    sys.input_matrix(x, B);
    for (int k = 1; k < relative_degree; ++k) {
      // The w-coefficients of ψ_k are Bᵀ∇ψ_{k−1}; they must vanish below the relative degree.
      gradient(h, k - 1, x, grad);
      if (!grad.allFinite())
        throw SetupError("relative-degree check of " + who + ": gradient of derivative " +
                         std::to_string(k - 1) + " is not finite at sample state " +
                         std::to_string(s));
      for (int j = 0; j < B.cols(); ++j) {
        const double coef = grad.dot(B.col(j));
        const double scale = grad.norm() * B.col(j).norm();
        if (std::abs(coef) > tolerance * scale && std::abs(coef) > 1e-14) {
          std::ostringstream msg;
          msg << "relative degree of " << who << " is lower than declared (declared "
              << relative_degree << ", detected " << k << "): input " << j
              << " of w appears in derivative " << k << " with coefficient " << coef
              << " at sample state " << s;
          throw SetupError(msg.str());
        }
      }
    }
    set_state(x);
    evaluate(h, d);
    if (!d.finite())
      throw SetupError("relative-degree check of " + who +
                       ": derivatives are not finite at sample state " + std::to_string(s));
  }
}

int LieDerivativeEngine::detect_relative_degree(const ScalarField& h, const Eigen::VectorXd& x,
                                                double tolerance, int from) {
  const System& sys = *system_;
  const int n = sys.state_dim();
  Eigen::VectorXd grad(n);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, sys.augmented_input_dim());
  sys.input_matrix(x, B);
  for (int k = std::max(from, 1); k <= kMaxRelativeDegree; ++k) {
    gradient(h, k - 1, x, grad);
    if (!grad.allFinite()) return k;  // not decidable here; the declared-degree check reports it
    for (int j = 0; j < B.cols(); ++j) {
      const double coef = grad.dot(B.col(j));
      if (std::abs(coef) > tolerance * grad.norm() * B.col(j).norm() && std::abs(coef) > 1e-14)
        return k;
    }
  }
  return kMaxRelativeDegree + 1;
}

}  // namespace hoclbf::control
