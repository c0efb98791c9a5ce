// hoclbf::math::Dual — forward-mode automatic differentiation with one tangent, nestable.
//
// Write a function once, templated on the scalar type, and evaluate it with Dual<double> to
// get a directional derivative, or with Dual<Dual<double>> (and deeper) for higher-order
// directional derivatives. The controller uses this to obtain every Lie derivative of a
// CLF/CBF up to its relative degree (docs/method.md §2–§3, docs/control.md) with no hand
// derivation. Eigen matrices of duals work (NumTraits and ScalarBinaryOpTraits below).
//
// Usage:
//   using hoclbf::math::Dual;
//   auto h = [](const auto& x) { using std::sin; return x * sin(x); };
//   Dual<double> x(0.3, 1.0);                     // value 0.3, tangent dx = 1
//   double dh = h(x).d;                           // h'(0.3)
//   Dual<Dual<double>> y(Dual<double>(0.3, 1.0), Dual<double>(1.0, 0.0));
//   double d2h = h(y).d.d;                        // h''(0.3)
//
// Generic code must call math functions unqualified after `using std::sqrt;` (etc.) so the
// overloads here are found by argument-dependent lookup for duals and std:: for double.
// Comparisons compare values only (derivatives of branches are the derivative of the branch
// taken). abs(x) at x = 0 takes the derivative of the + branch.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <type_traits>

namespace hoclbf::math {

template <class T>
struct Dual;

namespace detail {
template <class T>
struct IsDual : std::false_type {};
template <class T>
struct IsDual<Dual<T>> : std::true_type {};
}  // namespace detail

/// True for Dual<T> of any depth.
template <class T>
inline constexpr bool is_dual_v = detail::IsDual<std::remove_cvref_t<T>>::value;

/// A plain number that may be mixed with a dual (int, double, …).
template <class U>
concept Arithmetic = std::is_arithmetic_v<U>;

/// Value and one tangent: x + d·ε with ε² = 0. T is double or another Dual (nesting).
template <class T>
struct Dual {
  T v{};  ///< value
  T d{};  ///< tangent (directional derivative)

  constexpr Dual() = default;
  constexpr Dual(const T& value, const T& tangent) : v(value), d(tangent) {}
  /// A constant: tangent zero. Implicit so that `S x = 0.0;` and `2.0 * x` read naturally.
  template <Arithmetic U>
  constexpr Dual(U value) : v(T(value)), d(T(0)) {}  // NOLINT(google-explicit-constructor)
  /// A constant of the inner type (for nested duals): tangent zero.
  template <class U>
  requires(std::is_same_v<U, T> && !std::is_arithmetic_v<T>) constexpr Dual(const U& value)
      : v(value), d(T(0)) {}  // NOLINT(google-explicit-constructor)

  constexpr Dual& operator+=(const Dual& o) {
    v += o.v;
    d += o.d;
    return *this;
  }
  constexpr Dual& operator-=(const Dual& o) {
    v -= o.v;
    d -= o.d;
    return *this;
  }
  constexpr Dual& operator*=(const Dual& o) {
    d = d * o.v + v * o.d;
    v *= o.v;
    return *this;
  }
  constexpr Dual& operator/=(const Dual& o) {
    const T inv = T(1) / o.v;
    v *= inv;
    d = (d - v * o.d) * inv;
    return *this;
  }
};

// ---- arithmetic: dual ∘ dual ------------------------------------------------------------
template <class T>
constexpr Dual<T> operator+(const Dual<T>& a) {
  return a;
}
template <class T>
constexpr Dual<T> operator-(const Dual<T>& a) {
  return {-a.v, -a.d};
}
template <class T>
constexpr Dual<T> operator+(const Dual<T>& a, const Dual<T>& b) {
  return {a.v + b.v, a.d + b.d};
}
template <class T>
constexpr Dual<T> operator-(const Dual<T>& a, const Dual<T>& b) {
  return {a.v - b.v, a.d - b.d};
}
template <class T>
constexpr Dual<T> operator*(const Dual<T>& a, const Dual<T>& b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d};
}
template <class T>
constexpr Dual<T> operator/(const Dual<T>& a, const Dual<T>& b) {
  const T q = a.v / b.v;
  return {q, (a.d - q * b.d) / b.v};
}

// ---- arithmetic: dual ∘ plain number (any depth) ----------------------------------------
template <class T, Arithmetic U>
constexpr Dual<T> operator+(const Dual<T>& a, U b) {
  return {a.v + b, a.d};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator+(U a, const Dual<T>& b) {
  return {a + b.v, b.d};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator-(const Dual<T>& a, U b) {
  return {a.v - b, a.d};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator-(U a, const Dual<T>& b) {
  return {a - b.v, -b.d};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator*(const Dual<T>& a, U b) {
  return {a.v * b, a.d * b};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator*(U a, const Dual<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator/(const Dual<T>& a, U b) {
  return {a.v / b, a.d / b};
}
template <class T, Arithmetic U>
constexpr Dual<T> operator/(U a, const Dual<T>& b) {
  const T q = a / b.v;
  return {q, -q * b.d / b.v};
}

// ---- arithmetic: Dual<T> ∘ T for nested duals (T itself a dual) -------------------------
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator+(const Dual<T>& a, const T& b) {
  return {a.v + b, a.d};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator+(const T& a, const Dual<T>& b) {
  return {a + b.v, b.d};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator-(const Dual<T>& a, const T& b) {
  return {a.v - b, a.d};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator-(const T& a, const Dual<T>& b) {
  return {a - b.v, -b.d};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator*(const Dual<T>& a, const T& b) {
  return {a.v * b, a.d * b};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator*(const T& a, const Dual<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator/(const Dual<T>& a, const T& b) {
  return {a.v / b, a.d / b};
}
template <class T>
requires is_dual_v<T>
constexpr Dual<T> operator/(const T& a, const Dual<T>& b) {
  const T q = a / b.v;
  return {q, -q * b.d / b.v};
}

// ---- value access -----------------------------------------------------------------------
/// The innermost double of a (possibly nested) dual; identity for plain numbers.
template <Arithmetic U>
constexpr double value_of(U x) {
  return static_cast<double>(x);
}
template <class T>
constexpr double value_of(const Dual<T>& x) {
  return value_of(x.v);
}

/// True when every component (value and all tangents) is finite.
template <Arithmetic U>
bool all_finite(U x) {
  return std::isfinite(static_cast<double>(x));
}
template <class T>
bool all_finite(const Dual<T>& x) {
  return all_finite(x.v) && all_finite(x.d);
}

// ---- comparisons (on the value) ---------------------------------------------------------
#define HOCLBF_DUAL_COMPARISON(OP)                                 \
  template <class T>                                               \
  constexpr bool operator OP(const Dual<T>& a, const Dual<T>& b) { \
    return a.v OP b.v;                                             \
  }                                                                \
  template <class T, Arithmetic U>                                 \
  constexpr bool operator OP(const Dual<T>& a, U b) {              \
    return a.v OP b;                                               \
  }                                                                \
  template <class T, Arithmetic U>                                 \
  constexpr bool operator OP(U a, const Dual<T>& b) {              \
    return a OP b.v;                                               \
  }                                                                \
  template <class T>                                               \
  requires is_dual_v<T>                                            \
  constexpr bool operator OP(const Dual<T>& a, const T& b) {       \
    return a.v OP b;                                               \
  }                                                                \
  template <class T>                                               \
  requires is_dual_v<T>                                            \
  constexpr bool operator OP(const T& a, const Dual<T>& b) {       \
    return a OP b.v;                                               \
  }
HOCLBF_DUAL_COMPARISON(<)
HOCLBF_DUAL_COMPARISON(>)
HOCLBF_DUAL_COMPARISON(<=)
HOCLBF_DUAL_COMPARISON(>=)
HOCLBF_DUAL_COMPARISON(==)
HOCLBF_DUAL_COMPARISON(!=)
#undef HOCLBF_DUAL_COMPARISON

// ---- elementary functions (chain rule: f(v + dε) = f(v) + f'(v) d ε) --------------------
template <class T>
Dual<T> sqrt(const Dual<T>& a) {
  using std::sqrt;
  const T s = sqrt(a.v);
  return {s, a.d / (2.0 * s)};
}
template <class T>
Dual<T> sin(const Dual<T>& a) {
  using std::cos;
  using std::sin;
  return {sin(a.v), cos(a.v) * a.d};
}
template <class T>
Dual<T> cos(const Dual<T>& a) {
  using std::cos;
  using std::sin;
  return {cos(a.v), -sin(a.v) * a.d};
}
template <class T>
Dual<T> tan(const Dual<T>& a) {
  using std::tan;
  const T t = tan(a.v);
  return {t, (1.0 + t * t) * a.d};
}
template <class T>
Dual<T> exp(const Dual<T>& a) {
  using std::exp;
  const T e = exp(a.v);
  return {e, e * a.d};
}
template <class T>
Dual<T> log(const Dual<T>& a) {
  using std::log;
  return {log(a.v), a.d / a.v};
}
template <class T>
Dual<T> abs(const Dual<T>& a) {
  return a.v < 0.0 ? Dual<T>{-a.v, -a.d} : a;
}
template <class T>
Dual<T> fabs(const Dual<T>& a) {
  return abs(a);
}
template <class T>
Dual<T> atan(const Dual<T>& a) {
  using std::atan;
  return {atan(a.v), a.d / (1.0 + a.v * a.v)};
}
template <class T>
Dual<T> asin(const Dual<T>& a) {
  using std::asin;
  using std::sqrt;
  return {asin(a.v), a.d / sqrt(1.0 - a.v * a.v)};
}
template <class T>
Dual<T> acos(const Dual<T>& a) {
  using std::acos;
  using std::sqrt;
  return {acos(a.v), -a.d / sqrt(1.0 - a.v * a.v)};
}
template <class T>
Dual<T> atan2(const Dual<T>& y, const Dual<T>& x) {
  using std::atan2;
  return {atan2(y.v, x.v), (x.v * y.d - y.v * x.d) / (x.v * x.v + y.v * y.v)};
}
/// x^a for a constant exponent; d(x^a) = a x^(a−1) dx.
template <class T, Arithmetic U>
Dual<T> pow(const Dual<T>& x, U a) {
  using std::pow;
  const double ad = static_cast<double>(a);
  return {pow(x.v, ad), ad * pow(x.v, ad - 1.0) * x.d};
}
/// a^x for a constant base; d(a^x) = a^x ln(a) dx.
template <class T, Arithmetic U>
Dual<T> pow(U a, const Dual<T>& x) {
  using std::log;
  using std::pow;
  const double ad = static_cast<double>(a);
  const T p = pow(ad, x.v);
  return {p, p * std::log(ad) * x.d};
}
/// x^y; d(x^y) = x^y (y' ln x + y x'/x).
template <class T>
Dual<T> pow(const Dual<T>& x, const Dual<T>& y) {
  using std::log;
  using std::pow;
  const T p = pow(x.v, y.v);
  return {p, p * (y.d * log(x.v) + y.v * x.d / x.v)};
}
template <class T>
bool isfinite(const Dual<T>& a) {
  return all_finite(a);
}
template <class T>
bool isnan(const Dual<T>& a) {
  return !(a.v == a.v);
}

/// Dual nested k times over double: DualN<0> = double, DualN<2> = Dual<Dual<double>>.
template <int K>
struct DualNest {
  using type = Dual<typename DualNest<K - 1>::type>;
};
template <>
struct DualNest<0> {
  using type = double;
};
template <int K>
using DualN = typename DualNest<K>::type;

/// Nesting depth: 0 for double, 1 for Dual<double>, …
template <class S>
inline constexpr int dual_depth_v = 0;
template <class T>
inline constexpr int dual_depth_v<Dual<T>> = 1 + dual_depth_v<T>;

}  // namespace hoclbf::math

namespace Eigen {

template <class T>
struct NumTraits<hoclbf::math::Dual<T>> : GenericNumTraits<hoclbf::math::Dual<T>> {
  using Real = hoclbf::math::Dual<T>;
  using NonInteger = hoclbf::math::Dual<T>;
  using Literal = hoclbf::math::Dual<T>;
  using Nested = hoclbf::math::Dual<T>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2 * NumTraits<T>::ReadCost,
    AddCost = 2 * NumTraits<T>::AddCost,
    MulCost = 3 * NumTraits<T>::MulCost + NumTraits<T>::AddCost
  };
  static inline Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static inline Real dummy_precision() { return Real(1e-12); }
  static inline Real highest() { return Real(std::numeric_limits<double>::max()); }
  static inline Real lowest() { return Real(std::numeric_limits<double>::lowest()); }
  static inline Real infinity() { return Real(std::numeric_limits<double>::infinity()); }
  static inline Real quiet_NaN() { return Real(std::numeric_limits<double>::quiet_NaN()); }
  static inline int digits10() { return std::numeric_limits<double>::digits10; }
  static inline int digits() { return std::numeric_limits<double>::digits; }
};

// Matrices of duals times plain doubles (M * 2.0, x.cast<...>() arithmetic) stay duals.
template <class T, typename BinaryOp>
struct ScalarBinaryOpTraits<hoclbf::math::Dual<T>, double, BinaryOp> {
  using ReturnType = hoclbf::math::Dual<T>;
};
template <class T, typename BinaryOp>
struct ScalarBinaryOpTraits<double, hoclbf::math::Dual<T>, BinaryOp> {
  using ReturnType = hoclbf::math::Dual<T>;
};

}  // namespace Eigen
