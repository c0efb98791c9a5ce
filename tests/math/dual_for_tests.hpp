// A deliberately minimal forward-mode dual number, used only by tests to prove that the
// scalar-generic code (quaternions, rocket dynamics) compiles and differentiates with a
// non-double scalar, including nested duals. It is not the library's AD type
// (include/hoclbf/math/autodiff.hpp); it has exactly the operations the generic code may use
// (+ − * /, sqrt, sin, cos, atan2), so a stray std::sqrt or a double-only construct in the
// generic code fails to compile here.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <type_traits>

namespace hoclbf::test_dual {

template <class T>
struct Dual {
  T val{};
  T der{};

  Dual() = default;
  Dual(T v, T d) : val(v), der(d) {}
  // From a plain number (also for nested duals): a constant, derivative zero. Explicit, so
  // generic code that mixes S with a bare double (S * 2.0) fails to compile in the tests.
  template <class U, class = std::enable_if_t<std::is_arithmetic_v<U>>>
  explicit Dual(U v) : val(T(v)), der(T(0)) {}

  Dual& operator+=(const Dual& o) { return *this = *this + o; }
  Dual& operator-=(const Dual& o) { return *this = *this - o; }
  Dual& operator*=(const Dual& o) { return *this = *this * o; }
  Dual& operator/=(const Dual& o) { return *this = *this / o; }

  friend Dual operator+(const Dual& a, const Dual& b) { return {a.val + b.val, a.der + b.der}; }
  friend Dual operator-(const Dual& a, const Dual& b) { return {a.val - b.val, a.der - b.der}; }
  friend Dual operator-(const Dual& a) { return {-a.val, -a.der}; }
  friend Dual operator*(const Dual& a, const Dual& b) {
    return {a.val * b.val, a.der * b.val + a.val * b.der};
  }
  friend Dual operator/(const Dual& a, const Dual& b) {
    return {a.val / b.val, (a.der * b.val - a.val * b.der) / (b.val * b.val)};
  }
  friend Dual sqrt(const Dual& a) {
    using std::sqrt;
    const T s = sqrt(a.val);
    return {s, a.der / (T(2) * s)};
  }
  friend Dual sin(const Dual& a) {
    using std::cos;
    using std::sin;
    return {sin(a.val), cos(a.val) * a.der};
  }
  friend Dual cos(const Dual& a) {
    using std::cos;
    using std::sin;
    return {cos(a.val), -sin(a.val) * a.der};
  }
  friend Dual atan2(const Dual& y, const Dual& x) {
    using std::atan2;
    return {atan2(y.val, x.val), (x.val * y.der - y.val * x.der) / (x.val * x.val + y.val * y.val)};
  }
};

using D1 = Dual<double>;
using D2 = Dual<Dual<double>>;

/// Value of a (possibly nested) dual or a double.
inline double value(double x) {
  return x;
}
template <class T>
double value(const Dual<T>& x) {
  return value(x.val);
}

}  // namespace hoclbf::test_dual

namespace Eigen {
template <class T>
struct NumTraits<hoclbf::test_dual::Dual<T>> : GenericNumTraits<hoclbf::test_dual::Dual<T>> {
  using Real = hoclbf::test_dual::Dual<T>;
  using NonInteger = hoclbf::test_dual::Dual<T>;
  using Literal = hoclbf::test_dual::Dual<T>;
  using Nested = hoclbf::test_dual::Dual<T>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2 * NumTraits<T>::ReadCost,
    AddCost = 2 * NumTraits<T>::AddCost,
    MulCost = 3 * NumTraits<T>::MulCost
  };
};
}  // namespace Eigen
