// The true rocket of a mismatch run (models/rocket_mismatch.hpp): its ẋ against the
// equations of docs/method.md §8 written out by hand with the true parameters and the
// delivered thrust T' = s·R(θ_mis)·R(θ_gimbal)·T (rotations by Rodrigues' formula).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "allocation_counter.hpp"
#include "hoclbf/models/rocket_mismatch.hpp"

namespace hoclbf::models {
namespace {

using R = Rocket6DoF;
using V3 = Eigen::Vector3d;

Eigen::Matrix3d skew(const V3& a) {
  Eigen::Matrix3d K;
  K << 0, -a(2), a(1), a(2), 0, -a(0), -a(1), a(0), 0;
  return K;
}

// Rodrigues: R = I + sin θ K + (1 − cos θ) K², K = [n×], n = θ/|θ|.
Eigen::Matrix3d rodrigues(const V3& theta) {
  const double a = theta.norm();
  if (a == 0.0) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d K = skew(theta / a);
  return Eigen::Matrix3d::Identity() + std::sin(a) * K + (1.0 - std::cos(a)) * K * K;
}

// C_IB of a unit scalar-first quaternion, written out.
Eigen::Matrix3d dcm(const Eigen::Vector4d& q) {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix3d C;
  C << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return C;
}

struct Truth {
  double alpha = 0.01, m_extra = 0.0;
  Eigen::Matrix3d J = 0.01 * Eigen::Matrix3d::Identity();
  V3 r_T{0.0, 0.0, -0.01};
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();  // commanded → delivered thrust
};

// ẋ by hand: ṁ = −α‖T'‖, ṙ = C v, v̇ = Cᵀg + T'/(m + Δm) − ω×v, q̇ = ½ q ⊗ (0, ω),
// ω̇ = J⁻¹(r_T × T' + e_z τ_roll − ω × Jω); the roll torque passes through unchanged.
constexpr double kRollTorque = 1.5e-3;

Eigen::VectorXd by_hand(const Eigen::VectorXd& x, const V3& T_cmd, const Truth& t) {
  const double m = x(0);
  const V3 v = x.segment<3>(4), w = x.segment<3>(11);
  const Eigen::Vector4d q = x.segment<4>(7);
  const Eigen::Matrix3d C = dcm(q);
  const V3 T = t.A * T_cmd;
  Eigen::VectorXd f(14);
  f(0) = -t.alpha * T.norm();
  f.segment<3>(1) = C * v;
  f.segment<3>(4) = C.transpose() * V3(0, 0, -1) + T / (m + t.m_extra) - w.cross(v);
  f(7) = -0.5 * (q(1) * w(0) + q(2) * w(1) + q(3) * w(2));
  f(8) = 0.5 * (q(0) * w(0) + q(2) * w(2) - q(3) * w(1));
  f(9) = 0.5 * (q(0) * w(1) + q(3) * w(0) - q(1) * w(2));
  f(10) = 0.5 * (q(0) * w(2) + q(1) * w(1) - q(2) * w(0));
  f.segment<3>(11) =
      t.J.inverse() * (t.r_T.cross(T) + V3(0.0, 0.0, kRollTorque) - w.cross(t.J * w));
  return f;
}

Eigen::VectorXd state() {
  const Eigen::Vector4d q = Eigen::Vector4d(0.95, 0.1, -0.2, 0.15).normalized();
  return R::make_state(1.6, V3(1, 2, 3), V3(0.3, -0.2, -1.1), q, V3(0.05, -0.1, 0.02));
}
const V3 kThrust(0.2, -0.1, 1.7);
const Eigen::VectorXd kInput = R::make_input(kThrust, kRollTorque);

Eigen::VectorXd plant_xdot(const RocketMismatch& mis) {
  const MismatchedRocket plant(Rocket6DoFParameters{}, mis);
  Eigen::VectorXd xdot(14);
  plant.dynamics(state(), kInput, xdot);
  return xdot;
}

void expect_near(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_NEAR(a(i), b(i), 1e-13) << "entry " << i;
}

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(MismatchedRocket, DefaultsAreTheModelExactly) {
  const Rocket6DoF model;
  EXPECT_EQ(plant_xdot({}), Eigen::VectorXd(model.dynamics(state(), kInput)));
  expect_near(plant_xdot({}), by_hand(state(), kThrust, Truth{}));
}

TEST(MismatchedRocket, ThrustScaleScalesTheDeliveredThrust) {
  RocketMismatch mis;
  mis.thrust_scale = 0.9;
  Truth t;
  t.A = 0.9 * Eigen::Matrix3d::Identity();
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, MisalignmentRotatesTheThrustAboutItsAxis) {
  RocketMismatch mis;
  mis.misalignment = V3(0.5, -1.0, 0.2) * kDeg;
  Truth t;
  t.A = rodrigues(mis.misalignment);
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, GimbalBiasRotatesAboutBodyXThenMisalignment) {
  RocketMismatch mis;
  mis.gimbal_bias = Eigen::Vector2d(1.0, 0.0) * kDeg;
  mis.misalignment = V3(0.0, 0.0, 30.0) * kDeg;
  mis.thrust_scale = 1.1;
  Truth t;
  t.A = 1.1 * rodrigues(V3(0, 0, 30.0 * kDeg)) * rodrigues(V3(1.0 * kDeg, 0, 0));
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, InertiaFromJDiagAndJScale) {
  RocketMismatch mis;
  mis.J_diag = V3(0.012, 0.011, 0.02);
  mis.J_scale = 1.05;
  Truth t;
  t.J = 1.05 * Eigen::Vector3d(0.012, 0.011, 0.02).asDiagonal();
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, ThrustPointOffsetMakesATorque) {
  RocketMismatch mis;
  mis.r_T_offset = V3(0.002, -0.001, 0.0);
  Truth t;
  t.r_T = V3(0.002, -0.001, -0.01);
  const Eigen::VectorXd f = plant_xdot(mis);
  expect_near(f, by_hand(state(), kThrust, t));
  EXPECT_GT(std::abs(f(11) - plant_xdot({})(11)), 1e-3);
}

TEST(MismatchedRocket, AlphaIsTheTrueMassFlow) {
  RocketMismatch mis;
  mis.alpha = 0.012;
  Truth t;
  t.alpha = 0.012;
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, MassOffsetSlowsTheTranslationOnly) {
  RocketMismatch mis;
  mis.mass_offset = 0.1;
  Truth t;
  t.m_extra = 0.1;
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, EngineFlamesOutAtTheTrueDryMass) {
  RocketMismatch mis;
  mis.m_dry = 1.7;  // above the state's m = 1.6: tanks empty
  Truth t;
  expect_near(plant_xdot(mis), by_hand(state(), V3::Zero(), t));
  mis.m_dry = 1.5;
  expect_near(plant_xdot(mis), by_hand(state(), kThrust, t));
}

TEST(MismatchedRocket, DisturbanceForceActsOnThePhysicalMass) {
  RocketMismatch mis;
  mis.mass_offset = 0.4;
  const MismatchedRocket plant(Rocket6DoFParameters{}, mis);
  Eigen::VectorXd d(6);
  d << 0.1, -0.2, 0.05, 0.0, 0.0, 1e-4;
  Eigen::VectorXd xdot = Eigen::VectorXd::Zero(14);
  plant.add_disturbance(state(), d, xdot);
  const Eigen::Matrix3d C = dcm(state().segment<4>(7));
  const V3 expect = C.transpose() * d.head<3>() / (1.6 + 0.4);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(xdot(4 + i), expect(i), 1e-15);
  EXPECT_NEAR(xdot(13), 1e-4 / 0.01, 1e-15);
}

TEST(MismatchedRocket, RejectsAnInvalidTrueVehicle) {
  RocketMismatch mis;
  mis.thrust_scale = 0.0;
  EXPECT_THROW(MismatchedRocket(Rocket6DoFParameters{}, mis), std::invalid_argument);
  mis = {};
  mis.mass_offset = -1.0;  // m_dry + offset = 0
  EXPECT_THROW(MismatchedRocket(Rocket6DoFParameters{}, mis), std::invalid_argument);
  mis = {};
  mis.alpha = -0.1;
  EXPECT_THROW(MismatchedRocket(Rocket6DoFParameters{}, mis), std::invalid_argument);
}

TEST(MismatchedRocket, DynamicsAllocatesNothing) {
  RocketMismatch mis;
  mis.mass_offset = 0.1;
  mis.thrust_scale = 0.95;
  const MismatchedRocket plant(Rocket6DoFParameters{}, mis);
  const Eigen::VectorXd x = state(), u = kInput;
  Eigen::VectorXd xdot(14), d = Eigen::VectorXd::Ones(6);
  hoclbf::testing::AllocationCounter counter;
  for (int i = 0; i < 100; ++i) {
    plant.dynamics(x, u, xdot);
    plant.add_disturbance(x, d, xdot);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace hoclbf::models
