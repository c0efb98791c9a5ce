// Quaternion utilities (docs/method.md §8) against independent references: the Hamilton
// sandwich product, Eigen's own quaternion class, Rodrigues' formula, finite differences.
#include "hoclbf/math/quaternion.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "dual_for_tests.hpp"

namespace {

using hoclbf::math::Mat3;
using hoclbf::math::Quat;
using hoclbf::math::Vec3;
namespace hm = hoclbf::math;

std::vector<Quat<double>> random_unit_quaternions(int count, unsigned seed = 7) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Quat<double>> qs;
  for (int i = 0; i < count; ++i) {
    Quat<double> q(n(gen), n(gen), n(gen), n(gen));
    qs.push_back(q / q.norm());
  }
  return qs;
}

Vec3<double> random_vector(std::mt19937& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  return {n(gen), n(gen), n(gen)};
}

TEST(Quaternion, DcmIsOrthonormalWithUnitDeterminant) {
  for (const auto& q : random_unit_quaternions(50)) {
    const Mat3<double> c = hm::dcm(q);
    EXPECT_LT((c.transpose() * c - Mat3<double>::Identity()).norm(), 1e-14);
    EXPECT_NEAR(c.determinant(), 1.0, 1e-14);
  }
}

TEST(Quaternion, DcmTimesVectorEqualsSandwichProduct) {
  std::mt19937 gen(11);
  for (const auto& q : random_unit_quaternions(50)) {
    const Vec3<double> v = random_vector(gen);
    const Quat<double> sandwich = hm::product(hm::product(q, hm::pure(v)), hm::conjugate(q));
    EXPECT_NEAR(sandwich(0), 0.0, 1e-14);
    EXPECT_LT((hm::dcm(q) * v - sandwich.tail<3>()).norm(), 1e-14);
  }
}

TEST(Quaternion, DcmOfNonUnitQuaternionIsSandwichProduct) {
  // The homogeneous form keeps dcm(q)v = q ⊗ v ⊗ q* off the unit sphere too.
  std::mt19937 gen(12);
  const Quat<double> q(0.9, -0.4, 1.3, 0.2);
  const Vec3<double> v = random_vector(gen);
  const Quat<double> sandwich = hm::product(hm::product(q, hm::pure(v)), hm::conjugate(q));
  EXPECT_LT((hm::dcm(q) * v - sandwich.tail<3>()).norm(), 1e-13);
}

TEST(Quaternion, DcmMatchesEigenQuaternionRotationMatrix) {
  for (const auto& q : random_unit_quaternions(50)) {
    const Eigen::Quaterniond e(q(0), q(1), q(2), q(3));  // Eigen: Hamilton, (w, x, y, z)
    EXPECT_LT((hm::dcm(q) - e.toRotationMatrix()).norm(), 1e-14);
  }
}

TEST(Quaternion, RotateEqualsDcmTimesVector) {
  std::mt19937 gen(13);
  for (const auto& q : random_unit_quaternions(20)) {
    const Vec3<double> v = random_vector(gen);
    EXPECT_LT((hm::rotate(q, v) - hm::dcm(q) * v).norm(), 1e-15);
  }
}

TEST(Quaternion, XiTimesOmegaEqualsQuaternionTimesPureOmega) {
  std::mt19937 gen(17);
  for (const auto& q : random_unit_quaternions(50)) {
    const Vec3<double> w = random_vector(gen);
    const Quat<double> via_xi = 0.5 * hm::xi(q) * w;
    const Quat<double> via_product = 0.5 * hm::product(q, hm::pure(w));
    EXPECT_LT((via_xi - via_product).norm(), 1e-15);
  }
}

TEST(Quaternion, XiColumnsAreOrthogonalToQ) {
  // qᵀΞ(q) = 0 is why q̇ = ½Ξω preserves ‖q‖; ΞᵀΞ = ‖q‖² I.
  for (const auto& q : random_unit_quaternions(20)) {
    const auto x = hm::xi(q);
    EXPECT_LT((q.transpose() * x).norm(), 1e-15);
    EXPECT_LT((x.transpose() * x - Mat3<double>::Identity()).norm(), 1e-14);
  }
}

TEST(Quaternion, DcmDerivativeEqualsDcmTimesSkewOmegaByFiniteDifference) {
  // Ċ_IB = C_IB [ω×] along q̇ = ½ Ξ(q) ω (method.md §8): central difference along the exact
  // flow q(t) = q0 ⊗ exp(½ ω t) for constant body rate.
  std::mt19937 gen(19);
  const double eps = 1e-5;
  for (const auto& q : random_unit_quaternions(20)) {
    const Vec3<double> w = random_vector(gen);
    const double rate = w.norm();
    const auto flow = [&](double t) { return hm::product(q, hm::from_axis_angle(w, rate * t)); };
    const Mat3<double> c_dot_fd = (hm::dcm(flow(eps)) - hm::dcm(flow(-eps))) / (2.0 * eps);
    EXPECT_LT((c_dot_fd - hm::dcm(q) * hm::skew(w)).norm(), 1e-9);
  }
}

TEST(Quaternion, SkewMatrixTimesVectorIsCrossProduct) {
  std::mt19937 gen(23);
  for (int i = 0; i < 20; ++i) {
    const Vec3<double> a = random_vector(gen), b = random_vector(gen);
    EXPECT_LT((hm::skew(a) * b - a.cross(b)).norm(), 1e-15);
    EXPECT_EQ((hm::skew(a) + hm::skew(a).transpose()).norm(), 0.0);  // skew-symmetric
  }
}

TEST(Quaternion, ProductWithConjugateGivesSquaredNorm) {
  const Quat<double> q(0.9, -0.4, 1.3, 0.2);
  const Quat<double> r = hm::product(q, hm::conjugate(q));
  EXPECT_NEAR(r(0), q.squaredNorm(), 1e-15);
  EXPECT_LT(r.tail<3>().norm(), 1e-15);
}

TEST(Quaternion, ProductComposesRotations) {
  // C(p ⊗ q) = C(p) C(q): applying q then p.
  const auto qs = random_unit_quaternions(20, 29);
  for (std::size_t i = 0; i + 1 < qs.size(); i += 2) {
    const Mat3<double> composed = hm::dcm(hm::product(qs[i], qs[i + 1]));
    EXPECT_LT((composed - hm::dcm(qs[i]) * hm::dcm(qs[i + 1])).norm(), 1e-14);
  }
}

TEST(Quaternion, FromAxisAngleMatchesRodriguesFormula) {
  std::mt19937 gen(31);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int i = 0; i < 20; ++i) {
    const Vec3<double> axis = random_vector(gen) * 3.0;  // not unit: must be normalised
    const double th = angle(gen);
    const Vec3<double> k = axis.normalized();
    const Mat3<double> rodrigues = Mat3<double>::Identity() + std::sin(th) * hm::skew(k) +
                                   (1.0 - std::cos(th)) * hm::skew(k) * hm::skew(k);
    const Quat<double> q = hm::from_axis_angle(axis, th);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((hm::dcm(q) - rodrigues).norm(), 1e-14);
  }
}

TEST(Quaternion, QuarterTurnAboutZMapsXToY) {
  const Quat<double> q = hm::from_axis_angle(Vec3<double>(0, 0, 1), std::numbers::pi / 2);
  EXPECT_LT((hm::rotate(q, Vec3<double>(1, 0, 0)) - Vec3<double>(0, 1, 0)).norm(), 1e-15);
}

TEST(Quaternion, TiltAngleIsRotationAngleAboutHorizontalAxis) {
  for (double th : {0.0, 1e-9, 0.3, 1.5, 3.0, std::numbers::pi}) {
    const Quat<double> tilt_x = hm::from_axis_angle(Vec3<double>(1, 0, 0), th);
    const Quat<double> tilt_xy = hm::from_axis_angle(Vec3<double>(1, -2, 0), th);
    EXPECT_NEAR(hm::tilt_angle(tilt_x), th, 1e-15 + 1e-15 * th);
    EXPECT_NEAR(hm::tilt_angle(tilt_xy), th, 1e-15 + 1e-15 * th);
  }
}

TEST(Quaternion, TiltAngleIgnoresYawAboutBodyZ) {
  // Yaw about body z (q ⊗ q_z) leaves the body z axis, hence the tilt, unchanged.
  const Quat<double> tilted = hm::from_axis_angle(Vec3<double>(0.3, 1, 0), 0.7);
  const Quat<double> yawed = hm::product(tilted, hm::from_axis_angle(Vec3<double>(0, 0, 1), 2.1));
  EXPECT_NEAR(hm::tilt_angle(yawed), 0.7, 1e-14);
}

TEST(Quaternion, CosTiltEqualsAngleBetweenBodyAndInertialZ) {
  for (const auto& q : random_unit_quaternions(30, 37)) {
    const Vec3<double> body_z_in_i = hm::rotate(q, Vec3<double>(0, 0, 1));
    EXPECT_NEAR(hm::cos_tilt(q), body_z_in_i.z(), 1e-15);
    EXPECT_NEAR(std::cos(hm::tilt_angle(q)), body_z_in_i.z(), 1e-14);
  }
}

TEST(Quaternion, NormaliseGivesUnitQuaternionInSameDirection) {
  const Quat<double> q(0.9, -0.4, 1.3, 0.2);
  const Quat<double> u = hm::normalise(q);
  EXPECT_NEAR(u.norm(), 1.0, 1e-15);
  EXPECT_LT((u * q.norm() - q).norm(), 1e-15);
}

// ---- scalar-generic use (forward-mode duals), as the AD layer will use these functions ----

using hoclbf::test_dual::D1;
using hoclbf::test_dual::D2;

TEST(QuaternionGeneric, DualDerivativeOfDcmEqualsDcmTimesSkewOmega) {
  // Seed q with q̇ = ½Ξ(q)ω: the dual part of dcm(q) is then exactly Ċ_IB = C_IB [ω×].
  std::mt19937 gen(41);
  for (const auto& q : random_unit_quaternions(10, 43)) {
    const Vec3<double> w = random_vector(gen);
    const Quat<double> q_dot = 0.5 * hm::xi(q) * w;
    Quat<D1> qd;
    for (int i = 0; i < 4; ++i) qd(i) = D1(q(i), q_dot(i));
    const Mat3<D1> c = hm::dcm(qd);
    Mat3<double> c_dot;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) c_dot(i, j) = c(i, j).der;
    EXPECT_LT((c_dot - hm::dcm(q) * hm::skew(w)).norm(), 1e-14);
  }
}

TEST(QuaternionGeneric, NestedDualSecondDerivativeOfCosTiltMatchesAnalytic) {
  // cos θ(t) for q(t) = from_axis_angle(x̂, t): cos t, so d²/dt² = −cos t.
  const double t0 = 0.4;
  const D2 t(D1(t0, 1.0), D1(1.0, 0.0));
  const Vec3<D2> axis(D2(1.0), D2(0.0), D2(0.0));
  const D2 c = hm::cos_tilt(hm::normalise(hm::from_axis_angle(axis, t)));
  EXPECT_NEAR(c.val.val, std::cos(t0), 1e-15);
  EXPECT_NEAR(c.val.der, -std::sin(t0), 1e-15);
  EXPECT_NEAR(c.der.der, -std::cos(t0), 1e-14);
  const D2 th = hm::tilt_angle(hm::from_axis_angle(axis, t));
  EXPECT_NEAR(th.val.der, 1.0, 1e-14);
  EXPECT_NEAR(th.der.der, 0.0, 1e-13);
}

TEST(QuaternionGeneric, XiAndProductAgreeUnderDualScalar) {
  std::mt19937 gen(47);
  const Quat<double> q = random_unit_quaternions(1, 53)[0];
  const Vec3<double> w = random_vector(gen);
  Quat<D1> qd;
  Vec3<D1> wd;
  for (int i = 0; i < 4; ++i) qd(i) = D1(q(i), 1.0 + i);
  for (int i = 0; i < 3; ++i) wd(i) = D1(w(i), -0.5 * i);
  const Quat<D1> a = hm::xi(qd) * wd;
  const Quat<D1> b = hm::product(qd, hm::pure(wd));
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(a(i).val, b(i).val, 1e-15);
    EXPECT_NEAR(a(i).der, b(i).der, 1e-14);
  }
}

}  // namespace
