// hoclbf::math — quaternion and rotation utilities, generic on the scalar type
//
// Convention (docs/method.md §8): scalar-first Hamilton quaternion q = (q0, q1, q2, q3) =
// (q0, q_v), rotating BODY to INERTIAL: v_I = C_IB(q) v_B = q ⊗ (0, v_B) ⊗ q*.
// Every function is a template on the scalar S, so it works with double and with a
// forward-mode dual-number type (nested duals for second derivatives). The functions used
// inside dynamics (skew, product, conjugate, dcm, xi, rotate, cos_tilt) use only + − * and
// never branch on values; the others call sqrt/sin/cos/atan2 through argument-dependent
// lookup (`using std::sqrt; sqrt(x)`), so a dual type's overloads are found.
//
// Usage:
//   using namespace hoclbf::math;
//   Quat<double> q = from_axis_angle(Vec3<double>(0, 1, 0), 0.3);   // pitch by 0.3 rad
//   Mat3<double> C_IB = dcm(q);                                       // body → inertial
//   Vec3<double> v_I = rotate(q, v_B);                                // = C_IB * v_B
//   Vec4<double> q_dot = 0.5 * xi(q) * omega_B;                       // q̇ = ½ Ξ(q) ω
//   double tilt = tilt_angle(q);                                      // body z vs inertial z
//
// Non-unit q: dcm() uses the homogeneous quadratic form, so dcm(q) v = q ⊗ v ⊗ q* for any
// q and dcm(q) = ‖q‖² · (rotation matrix). Keep q unit (normalise after integration steps)
// for C_IB to be orthonormal.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace hoclbf::math {

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Vec4 = Eigen::Matrix<S, 4, 1>;
/// Quaternion storage (q0, q1, q2, q3), scalar first.
template <class S>
using Quat = Eigen::Matrix<S, 4, 1>;
template <class S>
using Mat3 = Eigen::Matrix<S, 3, 3>;
template <class S>
using Mat43 = Eigen::Matrix<S, 4, 3>;

namespace detail {
template <class D, int Rows>
constexpr void check_vector_size() {
  static_assert(D::ColsAtCompileTime == 1, "expected a column vector");
  static_assert(D::RowsAtCompileTime == Rows || D::RowsAtCompileTime == Eigen::Dynamic,
                "vector has the wrong fixed size");
}
}  // namespace detail

/// Identity rotation (1, 0, 0, 0).
template <class S = double>
Quat<S> identity_quaternion() {
  Quat<S> q;
  q << S(1), S(0), S(0), S(0);
  return q;
}

/// Cross-product matrix [v×], so that skew(a) * b = a × b.
template <class D>
Mat3<typename D::Scalar> skew(const Eigen::MatrixBase<D>& v) {
  detail::check_vector_size<D, 3>();
  using S = typename D::Scalar;
  Mat3<S> m;
  m << S(0), -v(2), v(1),  //
      v(2), S(0), -v(0),   //
      -v(1), v(0), S(0);
  return m;
}

/// Hamilton product p ⊗ q = (p0 q0 − p_v·q_v, p0 q_v + q0 p_v + p_v × q_v).
template <class DP, class DQ>
Quat<typename DP::Scalar> product(const Eigen::MatrixBase<DP>& p, const Eigen::MatrixBase<DQ>& q) {
  detail::check_vector_size<DP, 4>();
  detail::check_vector_size<DQ, 4>();
  using S = typename DP::Scalar;
  Quat<S> r;
  r(0) = p(0) * q(0) - p(1) * q(1) - p(2) * q(2) - p(3) * q(3);
  r(1) = p(0) * q(1) + p(1) * q(0) + p(2) * q(3) - p(3) * q(2);
  r(2) = p(0) * q(2) - p(1) * q(3) + p(2) * q(0) + p(3) * q(1);
  r(3) = p(0) * q(3) + p(1) * q(2) - p(2) * q(1) + p(3) * q(0);
  return r;
}

/// Conjugate q* = (q0, −q_v); the inverse rotation for unit q.
template <class D>
Quat<typename D::Scalar> conjugate(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  Quat<typename D::Scalar> r;
  r << q(0), -q(1), -q(2), -q(3);
  return r;
}

/// Pure quaternion (0, v), the embedding used in q ⊗ (0, v) ⊗ q*.
template <class D>
Quat<typename D::Scalar> pure(const Eigen::MatrixBase<D>& v) {
  detail::check_vector_size<D, 3>();
  using S = typename D::Scalar;
  Quat<S> r;
  r << S(0), v(0), v(1), v(2);
  return r;
}

/// C_IB(q), body → inertial (method.md §8). Homogeneous form
///   C = (q0² − q_v·q_v) I + 2 q_v q_vᵀ + 2 q0 [q_v×],
/// equal to the rotation matrix for unit q and to ‖q‖² times it otherwise.
template <class D>
Mat3<typename D::Scalar> dcm(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  using S = typename D::Scalar;
  const S w = q(0), x = q(1), y = q(2), z = q(3);
  const S ww = w * w, xx = x * x, yy = y * y, zz = z * z;
  const S two(2);
  Mat3<S> c;
  c(0, 0) = ww + xx - yy - zz;
  c(0, 1) = two * (x * y - w * z);
  c(0, 2) = two * (x * z + w * y);
  c(1, 0) = two * (x * y + w * z);
  c(1, 1) = ww - xx + yy - zz;
  c(1, 2) = two * (y * z - w * x);
  c(2, 0) = two * (x * z - w * y);
  c(2, 1) = two * (y * z + w * x);
  c(2, 2) = ww - xx - yy + zz;
  return c;
}

/// Ξ(q) = [−q_vᵀ ; q0 I + [q_v×]] (4×3), so that q̇ = ½ Ξ(q) ω_B = ½ q ⊗ (0, ω_B)
/// (method.md §8). Linear in q, so Ξ(q̇) is the derivative of Ξ along a trajectory.
template <class D>
Mat43<typename D::Scalar> xi(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  using S = typename D::Scalar;
  Mat43<S> m;
  m << -q(1), -q(2), -q(3),  //
      q(0), -q(3), q(2),     //
      q(3), q(0), -q(1),     //
      -q(2), q(1), q(0);
  return m;
}

/// C_IB(q) v: a body vector expressed in the inertial frame.
template <class DQ, class DV>
Vec3<typename DQ::Scalar> rotate(const Eigen::MatrixBase<DQ>& q, const Eigen::MatrixBase<DV>& v) {
  detail::check_vector_size<DV, 3>();
  return dcm(q) * v;
}

/// Cosine of the tilt angle between body z and inertial z, C_IB(2,2) = q0² − q1² − q2² + q3²
/// (for unit q: 1 − 2(q1² + q2²)). Polynomial, so it is the form to use in constraints.
template <class D>
typename D::Scalar cos_tilt(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  return q(0) * q(0) - q(1) * q(1) - q(2) * q(2) + q(3) * q(3);
}

/// Tilt angle θ ∈ [0, π] between body z and inertial z. Computed as
/// 2·atan2(√(q1² + q2²), √(q0² + q3²)), accurate near 0 and π where acos is not, and
/// independent of ‖q‖. Its derivative is singular at θ = 0: use cos_tilt() under AD.
template <class D>
typename D::Scalar tilt_angle(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  using S = typename D::Scalar;
  using std::atan2;
  using std::sqrt;
  const S b = sqrt(q(1) * q(1) + q(2) * q(2));
  const S a = sqrt(q(0) * q(0) + q(3) * q(3));
  return S(2) * atan2(b, a);
}

/// q / ‖q‖. The caller guarantees q ≠ 0 (no branch, so it stays differentiable).
template <class D>
Quat<typename D::Scalar> normalise(const Eigen::MatrixBase<D>& q) {
  detail::check_vector_size<D, 4>();
  using S = typename D::Scalar;
  using std::sqrt;
  const S inv_norm = S(1) / sqrt(q(0) * q(0) + q(1) * q(1) + q(2) * q(2) + q(3) * q(3));
  Quat<S> r;
  r << q(0) * inv_norm, q(1) * inv_norm, q(2) * inv_norm, q(3) * inv_norm;
  return r;
}

/// Unit quaternion of a rotation by `angle` (rad) about `axis` (any nonzero length; it is
/// normalised): (cos(θ/2), sin(θ/2) â).
template <class D>
Quat<typename D::Scalar> from_axis_angle(const Eigen::MatrixBase<D>& axis,
                                         const typename D::Scalar& angle) {
  detail::check_vector_size<D, 3>();
  using S = typename D::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S half = angle / S(2);
  const S s = sin(half) / sqrt(axis(0) * axis(0) + axis(1) * axis(1) + axis(2) * axis(2));
  Quat<S> q;
  q << cos(half), s * axis(0), s * axis(1), s * axis(2);
  return q;
}

}  // namespace hoclbf::math
