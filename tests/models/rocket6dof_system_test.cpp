// The rocket plugged into the controller's system description (control::System::from_model)
// and its Lie-derivative engine: the CBF/CLF derivatives of docs/method.md §8.1–§8.2 that the
// per-step program needs come out of the model's augmented-affine form f + B (T, ‖T‖) with
// the closed forms of §8 (glide slope, dry mass, attitude CLF).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "hoclbf/control/lie_derivatives.hpp"
#include "hoclbf/control/system.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;
using Eigen::VectorXd;
using hoclbf::control::Atom;
using hoclbf::control::LieDerivativeEngine;
using hoclbf::control::LieDerivatives;
using hoclbf::control::ScalarField;
using hoclbf::control::System;
using hoclbf::models::Rocket6DoF;
using hoclbf::models::Rocket6DoFParameters;
namespace hm = hoclbf::math;

constexpr int kM = Rocket6DoF::kMass, kR = Rocket6DoF::kPosition, kV = Rocket6DoF::kVelocity,
              kQ = Rocket6DoF::kAttitude, kW = Rocket6DoF::kRate;

Rocket6DoFParameters asymmetric_parameters() {
  Rocket6DoFParameters p;
  p.J << 0.010, 0.001, 0.0, 0.001, 0.020, 0.0, 0.0, 0.0, 0.015;
  return p;
}

System rocket_system(const Rocket6DoF& rocket) {
  return System::from_model(Rocket6DoF::kStateDim, Rocket6DoF::kInputDim,
                            {Atom::norm("thrust_norm", {0, 1, 2})}, rocket);
}

std::vector<VectorXd> random_states(int count, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<VectorXd> xs;
  for (int i = 0; i < count; ++i) {
    Vector4d q(1.0 + 0.3 * n(gen), 0.3 * n(gen), 0.3 * n(gen), 0.3 * n(gen));
    xs.emplace_back(Rocket6DoF::make_state(1.5 + 0.2 * n(gen), Vector3d(n(gen), n(gen), 4.0),
                                           Vector3d(n(gen), n(gen), n(gen)), q / q.norm(),
                                           Vector3d(n(gen), n(gen), n(gen))));
  }
  return xs;
}

TEST(Rocket6DoFSystem, GlideSlopeBarrierDerivativesMatchSection8_2) {
  // h = rᵀMr, M = diag(−cot²γ, −cot²γ, 1): ḣ = 2rᵀMṙ,
  // ḧ = 2ṙᵀMṙ + 2rᵀM(C_IB T/m + g) = a0 + aᵀ(T, ‖T‖) with a_‖T‖ = 0.
  const Rocket6DoF rocket(asymmetric_parameters());
  const System sys = rocket_system(rocket);
  const double cot2 = std::pow(1.0 / std::tan(rocket.parameters().glide_slope), 2);
  const ScalarField h([cot2](const auto& x) {
    return x(kR + 2) * x(kR + 2) - cot2 * (x(kR) * x(kR) + x(kR + 1) * x(kR + 1));
  });
  const Eigen::Matrix3d M = Vector3d(-cot2, -cot2, 1.0).asDiagonal();
  LieDerivativeEngine eng(sys);
  LieDerivatives d(2, Rocket6DoF::kAugmentedInputDim);
  for (const VectorXd& x : random_states(10, 3)) {
    const Vector3d r = x.segment<3>(kR);
    const Eigen::Matrix3d C = hm::dcm(x.segment<4>(kQ));
    const Vector3d r_dot = C * x.segment<3>(kV);
    eng.set_state(x);
    eng.evaluate(h, d);
    EXPECT_NEAR(d.psi(0), r.dot(M * r), 1e-12);
    EXPECT_NEAR(d.psi(1), 2.0 * r.dot(M * r_dot), 1e-12);
    EXPECT_NEAR(d.a0, 2.0 * r_dot.dot(M * r_dot) + 2.0 * r.dot(M * rocket.parameters().g_I), 1e-11);
    const Vector3d a_T = 2.0 * C.transpose() * M * r / x(kM);
    EXPECT_LT((d.a.head<3>() - a_T).norm(), 1e-11);
    EXPECT_NEAR(d.a(Rocket6DoF::kRollTorque), 0.0, 1e-14);  // roll torque: relative degree 3
    EXPECT_NEAR(d.a(Rocket6DoF::kThrustNormColumn), 0.0, 1e-14);
  }
}

TEST(Rocket6DoFSystem, DryMassBarrierHasOnlyTheNormAtomCoefficient) {
  // h = m − m_dry: ḣ = −α‖T‖ (relative degree 1; the SOC atom of §8.2).
  const Rocket6DoF rocket(asymmetric_parameters());
  const System sys = rocket_system(rocket);
  const double m_dry = rocket.parameters().m_dry;
  const ScalarField h([m_dry](const auto& x) { return x(kM) - m_dry; });
  LieDerivativeEngine eng(sys);
  LieDerivatives d(1, Rocket6DoF::kAugmentedInputDim);
  const VectorXd x = random_states(1, 5)[0];
  eng.set_state(x);
  eng.evaluate(h, d);
  EXPECT_NEAR(d.psi(0), x(kM) - m_dry, 1e-15);
  EXPECT_NEAR(d.a0, 0.0, 1e-15);
  VectorXd a_expected = VectorXd::Zero(Rocket6DoF::kAugmentedInputDim);
  a_expected(Rocket6DoF::kThrustNormColumn) = -rocket.parameters().alpha;  // no RCS mass flow
  EXPECT_LT((d.a - a_expected).norm(), 1e-15);
}

TEST(Rocket6DoFSystem, AttitudeClfSecondDerivativeMatchesSection8_1) {
  // V = ½‖q − q_d‖²: V̈ = ‖q̇‖² + e_qᵀ(½Ξ(q)ω̇ + ½Ξ(q̇)ω), ω̇ = J⁻¹(r_T×T + e_zτ − ω×Jω).
  const Rocket6DoF rocket(asymmetric_parameters());
  const System sys = rocket_system(rocket);
  const Vector4d q_d = hm::from_axis_angle(Vector3d(0.2, 1.0, 0.0), 0.1);
  const ScalarField V([q_d](const auto& x) {
    auto s = 0.5 * (x(kQ) - q_d(0)) * (x(kQ) - q_d(0));
    for (int i = 1; i < 4; ++i) s = s + 0.5 * (x(kQ + i) - q_d(i)) * (x(kQ + i) - q_d(i));
    return s;
  });
  const Eigen::Matrix3d J = rocket.parameters().J, J_inv = J.inverse();
  LieDerivativeEngine eng(sys);
  LieDerivatives d(2, Rocket6DoF::kAugmentedInputDim);
  for (const VectorXd& x : random_states(10, 7)) {
    const Vector4d q = x.segment<4>(kQ), e_q = q - q_d;
    const Vector3d w = x.segment<3>(kW);
    const Vector4d q_dot = 0.5 * hm::xi(q) * w;
    const Vector3d w_dot_free = -J_inv * w.cross(J * w);
    eng.set_state(x);
    eng.evaluate(V, d);
    EXPECT_NEAR(d.psi(1), e_q.dot(q_dot), 1e-13);
    EXPECT_NEAR(
        d.a0, q_dot.squaredNorm() + e_q.dot(0.5 * hm::xi(q) * w_dot_free + 0.5 * hm::xi(q_dot) * w),
        1e-11);
    const Eigen::RowVector3d a_T =
        0.5 * e_q.transpose() * hm::xi(q) * J_inv * hm::skew(rocket.parameters().r_T);
    EXPECT_LT((d.a.head<3>().transpose() - a_T).norm(), 1e-12);
    // The roll torque enters ω̇ through J⁻¹e_z: a_τ = ½ e_qᵀ Ξ(q) J⁻¹ e_z.
    EXPECT_NEAR(d.a(Rocket6DoF::kRollTorque), 0.5 * e_q.dot(hm::xi(q) * J_inv.col(2)), 1e-12);
    EXPECT_NEAR(d.a(Rocket6DoF::kThrustNormColumn), 0.0, 1e-14);
  }
}

TEST(Rocket6DoFSystem, DeclaredRelativeDegreesPassTheEngineCheck) {
  // Glide slope and attitude CLF are relative degree 2 in T, velocity CLF relative degree 1.
  const Rocket6DoF rocket(asymmetric_parameters());
  const System sys = rocket_system(rocket);
  LieDerivativeEngine eng(sys);
  const auto states = random_states(5, 11);
  const ScalarField altitude([](const auto& x) { return x(kR + 2) * x(kR + 2); });
  const ScalarField speed(
      [](const auto& x) { return x(kV) * x(kV) + x(kV + 1) * x(kV + 1) + x(kV + 2) * x(kV + 2); });
  EXPECT_NO_THROW(eng.check_relative_degree(altitude, 2, "altitude", states, 1e-8));
  EXPECT_NO_THROW(eng.check_relative_degree(speed, 1, "speed", states, 1e-8));
  EXPECT_ANY_THROW(eng.check_relative_degree(altitude, 3, "altitude", states, 1e-8));
}

}  // namespace
