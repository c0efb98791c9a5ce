// hoclbf::control — how a user describes a system: augmented-affine dynamics
// ẋ = f(x) + B(x)·w(u), w = (u, atoms) (docs/method.md §1), written ONCE over a generic
// scalar type so forward-mode AD (hoclbf::math::Dual) can differentiate it.
//
// Usage (Example 1 of docs/method.md §7, ẋᵢ = 10xᵢ² − 5xᵢ√uᵢ):
//   using namespace hoclbf::control;
//   System sys(2, 2, {Atom::sqrt("sqrt_u1", 0), Atom::sqrt("sqrt_u2", 1)},
//       [](const auto& x, auto& f) { f = 10.0 * x.cwiseProduct(x); },        // f(x)
//       [](const auto& x, auto& B) { B.setZero(); B(0, 2) = -5.0 * x(0);     // B(x): columns
//                                    B(1, 3) = -5.0 * x(1); });             // (u1,u2,√u1,√u2)
//   ScalarField h([](const auto& x) { return 1.0 - x(0); });                   // any CBF/CLF
//
// A model struct with `template <class S> void drift(const VecX<S>&, VecX<S>&) const` and
// `template <class S> void input_matrix(const VecX<S>&, MatX<S>&) const` plugs in with
// System::from_model(n, m_u, atoms, model). Generic code must use `using std::sqrt;` (etc.)
// and unqualified calls, so duals find their overloads (see math/autodiff.hpp).
//
// The output arguments arrive presized (f: n, B: n × (m_u + atoms), s: group dim); write
// every entry (B is NOT cleared for you). The callables are type-erased over the finite set
// of scalar types Scalar<0..kMaxRelativeDegree> (double, Dual<double>, …) at construction;
// calls never allocate.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "hoclbf/math/autodiff.hpp"

namespace hoclbf::control {

/// Highest relative degree a CLF/CBF may declare (the AD nests duals this deep).
inline constexpr int kMaxRelativeDegree = 4;

template <class S>
using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <class S>
using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

/// Scalar<k> = Dual nested k times over double.
template <int K>
using Scalar = math::DualN<K>;

/// Thrown at setup for a bad system/spec/setting; what() names the field, index and value.
class SetupError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {
template <class Seq>
struct ScalarTupleImpl;
template <int... K>
struct ScalarTupleImpl<std::integer_sequence<int, K...>> {
  template <template <class> class Of>
  using type = std::tuple<Of<Scalar<K>>...>;
};
/// std::tuple<Of<double>, Of<Dual<double>>, …, Of<Scalar<kMaxRelativeDegree>>>.
template <template <class> class Of>
using PerScalar = typename ScalarTupleImpl<
    std::make_integer_sequence<int, kMaxRelativeDegree + 1>>::template type<Of>;

template <class S>
using ScalarFn = std::function<S(const VecX<S>&)>;
template <class S>
using VectorFn = std::function<void(const VecX<S>&, VecX<S>&)>;

/// Calls f(std::get<K>(t), std::integral_constant<int, K>{}) for every K.
template <class Tuple, class F, std::size_t... I>
void for_each_index(Tuple& t, F&& f, std::index_sequence<I...>) {
  (f(std::get<I>(t), std::integral_constant<int, static_cast<int>(I)>{}), ...);
}
template <class Tuple, class F>
void for_each(Tuple& t, F&& f) {
  for_each_index(t, f, std::make_index_sequence<std::tuple_size_v<Tuple>>{});
}
}  // namespace detail

/// A scalar function of the state, h: ℝⁿ → ℝ, callable with every Scalar<k>.
/// Construct from a generic callable `[](const auto& x) { return …; }` (x is a VecX<S>).
class ScalarField {
 public:
  ScalarField() = default;
  template <class F>
  requires(!std::is_same_v<std::remove_cvref_t<F>, ScalarField>) explicit ScalarField(F f) {
    auto shared = std::make_shared<F>(std::move(f));
    detail::for_each(fns_, [&](auto& fn, auto k) {
      using S = Scalar<decltype(k)::value>;
      fn = [shared](const VecX<S>& x) -> S { return S((*shared)(x)); };
    });
  }
  template <class S>
  S operator()(const VecX<S>& x) const {
    return std::get<detail::ScalarFn<S>>(fns_)(x);
  }
  explicit operator bool() const { return static_cast<bool>(std::get<0>(fns_)); }

 private:
  detail::PerScalar<detail::ScalarFn> fns_;
};

/// A vector function of the state written into a presized output: out = F(x).
/// Construct from `[](const auto& x, auto& out) { … }`.
class VectorField {
 public:
  VectorField() = default;
  template <class F>
  requires(!std::is_same_v<std::remove_cvref_t<F>, VectorField>) explicit VectorField(F f) {
    auto shared = std::make_shared<F>(std::move(f));
    detail::for_each(fns_, [&](auto& fn, auto k) {
      using S = Scalar<decltype(k)::value>;
      fn = [shared](const VecX<S>& x, VecX<S>& out) { (*shared)(x, out); };
    });
  }
  template <class S>
  void operator()(const VecX<S>& x, VecX<S>& out) const {
    std::get<detail::VectorFn<S>>(fns_)(x, out);
  }
  explicit operator bool() const { return static_cast<bool>(std::get<0>(fns_)); }

 private:
  detail::PerScalar<detail::VectorFn> fns_;
};

/// Atom kinds (docs/method.md §1): each has a second-order-cone representation, given by its
/// entry in the atom table (src/control/atom_table.cpp).
enum class AtomKind {
  Norm,    ///< ‖u_S‖₂ over an index set S — convex, epigraph t ≥ ‖u_S‖
  Sqrt,    ///< √u_i (u_i ≥ 0) — concave, hypograph t ≤ √u_i
  Square,  ///< u_i² — convex, epigraph t ≥ u_i²
};

/// True for Norm and Square; Sqrt is concave (the atom table's convexity).
bool is_convex(AtomKind k);
std::string_view to_string(AtomKind k);

/// One nonlinear function of the input that appears linearly in the dynamics.
struct Atom {
  std::string name;
  AtomKind kind = AtomKind::Norm;
  std::vector<int> inputs;  ///< input indices: S for Norm, one index for Sqrt / Square

  static Atom norm(std::string name, std::vector<int> indices) {
    return {std::move(name), AtomKind::Norm, std::move(indices)};
  }
  static Atom sqrt(std::string name, int index) {
    return {std::move(name), AtomKind::Sqrt, {index}};
  }
  static Atom square(std::string name, int index) {
    return {std::move(name), AtomKind::Square, {index}};
  }
};

/// The dynamics ẋ = f(x) + B(x) w, w = (u₁…u_{m_u}, atom₁…atom_k) (docs/method.md §1).
/// f is evaluated with every Scalar<k> (nested Lie derivatives); B with double only (the
/// top-order coefficients a = Bᵀ∇ψ_{m−1}). Validates dimensions and atom indices.
class System {
 public:
  System() = default;
  /// drift(x, f): f presized to n. input_matrix(x, B): B presized n × (m_u + atoms.size()).
  template <class Drift, class InputMatrix>
  System(int state_dim, int input_dim, std::vector<Atom> atoms, Drift drift,
         InputMatrix input_matrix)
      : n_(state_dim), m_u_(input_dim), atoms_(std::move(atoms)), drift_(std::move(drift)) {
    input_matrix_ = [b = std::move(input_matrix)](const Eigen::VectorXd& x, Eigen::MatrixXd& B) {
      b(x, B);
    };
    validate();
  }

  /// From a struct with templated drift<S>(x, f) and input_matrix<S>(x, B) members.
  template <class Model>
  static System from_model(int state_dim, int input_dim, std::vector<Atom> atoms, Model model) {
    auto m = std::make_shared<Model>(std::move(model));
    return System(
        state_dim, input_dim, std::move(atoms), [m](const auto& x, auto& f) { m->drift(x, f); },
        [m](const auto& x, auto& B) { m->input_matrix(x, B); });
  }

  int state_dim() const { return n_; }
  int input_dim() const { return m_u_; }
  int atom_count() const { return static_cast<int>(atoms_.size()); }
  /// Dimension of w = (u, atoms).
  int augmented_input_dim() const { return m_u_ + atom_count(); }
  const std::vector<Atom>& atoms() const { return atoms_; }

  template <class S>
  void drift(const VecX<S>& x, VecX<S>& f) const {
    drift_(x, f);
  }
  void input_matrix(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const { input_matrix_(x, B); }

  /// w(u) = (u, φ₁(u), …) — for simulation and tests.
  void augmented_input(const Eigen::VectorXd& u, Eigen::VectorXd& w) const;
  /// ẋ = f(x) + B(x) w(u), allocating (for tests and offline use, not the real-time path).
  Eigen::VectorXd dynamics(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const;

 private:
  void validate() const;

  int n_ = 0;
  int m_u_ = 0;
  std::vector<Atom> atoms_;
  VectorField drift_;
  std::function<void(const Eigen::VectorXd&, Eigen::MatrixXd&)> input_matrix_;
};

}  // namespace hoclbf::control
