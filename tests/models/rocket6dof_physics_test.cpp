// Physics of the 6-DoF rocket (docs/method.md §8) checked against closed-form motion and
// conservation laws, integrated with the adaptive Dormand–Prince integrator at tight
// tolerance: free fall, hover, mass depletion, r̈_I = C_IB T/m + g, torque-free rigid body,
// constant-torque spin-up (gimbal and roll torque), and the drift of ‖q‖ under integration.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "hoclbf/math/integrators.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace {

using hoclbf::models::Rocket6DoF;
using hoclbf::models::Rocket6DoFParameters;
using State = Rocket6DoF::State<double>;
using Eigen::Vector3d;
using Eigen::Vector4d;
namespace hm = hoclbf::math;

constexpr int kM = Rocket6DoF::kMass, kR = Rocket6DoF::kPosition, kV = Rocket6DoF::kVelocity,
              kQ = Rocket6DoF::kAttitude, kW = Rocket6DoF::kRate;

using ThrustLaw = std::function<Vector3d(double t, const State& x)>;

/// Integrates ẋ = dynamics(x, T(t, x)) from 0 to t1 at tight tolerance.
State propagate(const Rocket6DoF& rocket, State x, double t1, const ThrustLaw& thrust,
                double rtol = 1e-12, double atol = 1e-13) {
  hm::Dopri5Settings s;
  s.rtol = rtol;
  s.atol = atol;
  hm::Dopri5<State> ode(Rocket6DoF::kStateDim, s);
  const auto rhs = [&](double t, const State& xs, State& dx) {
    rocket.dynamics(xs, Rocket6DoF::make_input(thrust(t, xs)), dx);
  };
  const auto r = ode.integrate(rhs, 0.0, t1, x);
  EXPECT_EQ(r.status, hm::IntegratorStatus::Success) << hm::to_string(r.status);
  return x;
}

Rocket6DoFParameters asymmetric_parameters() {
  // Distinct principal moments (and an off-diagonal product of inertia) so that the gyroscopic
  // term ω × Jω is active; the cancellation and conservation tests must hold anyway.
  Rocket6DoFParameters p;
  p.J << 0.010, 0.001, 0.0, 0.001, 0.020, 0.0, 0.0, 0.0, 0.015;
  return p;
}

Vector4d tilted_attitude() {
  return hm::from_axis_angle(Vector3d(0.3, -1.0, 0.2), 0.6);
}

// Unit-direction thrust of magnitude 1 + t rotating in the body frame: ‖T‖ = 1 + t exactly.
Vector3d growing_rotating_thrust(double t) {
  return (1.0 + t) * Vector3d(0.6 * std::sin(t), 0.6 * std::cos(t), 0.8);
}

TEST(Rocket6DoFPhysics, FreeFallFollowsBallisticParabolaWhileTumbling) {
  // T = 0: r(t) = r0 + C_IB(q0) v_B0 t + ½ g t², whatever the body does (it tumbles here).
  const Rocket6DoF rocket(asymmetric_parameters());
  const Vector3d r0(3.0, -1.0, 4.0), v_B0(0.5, -1.0, 0.2);
  const Vector4d q0 = tilted_attitude();
  const State x0 = Rocket6DoF::make_state(2.0, r0, v_B0, q0, Vector3d(0.8, -0.5, 1.1));
  const double t1 = 2.5;
  const State x = propagate(rocket, x0, t1, [](double, const State&) { return Vector3d::Zero(); });
  const Vector3d g = rocket.parameters().g_I;
  const Vector3d v_I0 = hm::dcm(q0) * v_B0;
  const Vector3d r_exact = r0 + v_I0 * t1 + 0.5 * g * t1 * t1;
  EXPECT_LT((x.segment<3>(kR) - r_exact).norm(), 1e-9);
  const Vector3d v_I = hm::dcm(x.segment<4>(kQ)) * x.segment<3>(kV);
  EXPECT_LT((v_I - (v_I0 + g * t1)).norm(), 1e-9);
  EXPECT_EQ(x(kM), 2.0);  // no thrust, no mass flow
}

TEST(Rocket6DoFPhysics, HoverThrustGivesZeroAccelerationsWhenUpright) {
  // Upright (and yawed: body z still vertical) at rest with T_B = −m C_BI g = (0, 0, m):
  // ṙ = 0, v̇ = 0, q̇ = 0, ω̇ = 0 (r_T ∥ T: no torque); only ṁ = −α m ‖g‖.
  const Rocket6DoF rocket;
  for (const Vector4d& q :
       {hm::identity_quaternion<double>(), hm::from_axis_angle(Vector3d(0, 0, 1), 1.2)}) {
    const State x =
        Rocket6DoF::make_state(1.7, Vector3d(1, 2, 3), Vector3d::Zero(), q, Vector3d::Zero());
    const Vector3d T = rocket.hover_thrust(x);
    EXPECT_LT((T - Vector3d(0, 0, 1.7)).norm(), 1e-15);
    const State dx = rocket.dynamics(x, Rocket6DoF::make_input(T));
    EXPECT_LT(dx.segment<3>(kR).norm(), 1e-15);
    EXPECT_LT(dx.segment<3>(kV).norm(), 1e-15);
    EXPECT_LT(dx.segment<4>(kQ).norm(), 1e-15);
    EXPECT_LT(dx.segment<3>(kW).norm(), 1e-15);
    EXPECT_NEAR(dx(kM), -rocket.parameters().alpha * 1.7, 1e-16);
  }
}

TEST(Rocket6DoFPhysics, HoverWithStateFeedbackThrustDepletesMassExponentially) {
  // T = −m C_BI g keeps the vehicle still, so ṁ = −α‖g‖ m: m(t) = m0 e^{−α‖g‖t}.
  const Rocket6DoF rocket;
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d(1, 2, 3), Vector3d::Zero(),
                                          hm::identity_quaternion<double>(), Vector3d::Zero());
  const double t1 = 20.0;
  const State x =
      propagate(rocket, x0, t1, [&](double, const State& xs) { return rocket.hover_thrust(xs); });
  const double alpha_g = rocket.parameters().alpha * rocket.parameters().g_I.norm();
  EXPECT_NEAR(x(kM), 2.0 * std::exp(-alpha_g * t1), 1e-11);
  EXPECT_LT((x.segment<3>(kR) - x0.segment<3>(kR)).norm(), 1e-12);
  EXPECT_LT(x.segment<3>(kV).norm(), 1e-12);
  EXPECT_LT((x.segment<4>(kQ) - x0.segment<4>(kQ)).norm(), 1e-12);
  EXPECT_LT(x.segment<3>(kW).norm(), 1e-12);
}

TEST(Rocket6DoFPhysics, ConstantThrustDepletesMassLinearly) {
  // m(t) = m0 − α‖T‖t for constant body thrust (off-axis, so the vehicle also rotates).
  const Rocket6DoF rocket;
  const Vector3d T(0.3, -0.4, 2.0);
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d(0, 0, 5), Vector3d(0.1, 0, -0.3),
                                          tilted_attitude(), Vector3d(0.1, 0.2, 0.0));
  const double t1 = 5.0;
  const State x = propagate(rocket, x0, t1, [&](double, const State&) { return T; });
  EXPECT_NEAR(x(kM), 2.0 - rocket.parameters().alpha * T.norm() * t1, 1e-12);
}

TEST(Rocket6DoFPhysics, TimeVaryingThrustDepletesMassByIntegralOfNorm) {
  // ‖T(t)‖ = 1 + t: m(t) = m0 − α (t + t²/2).
  const Rocket6DoF rocket(asymmetric_parameters());
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d(0, 0, 5), Vector3d::Zero(),
                                          hm::identity_quaternion<double>(), Vector3d::Zero());
  const double t1 = 3.0;
  const State x =
      propagate(rocket, x0, t1, [](double t, const State&) { return growing_rotating_thrust(t); });
  EXPECT_NEAR(x(kM), 2.0 - rocket.parameters().alpha * (t1 + 0.5 * t1 * t1), 1e-12);
}

TEST(Rocket6DoFPhysics, PositionSecondDerivativeIsInertialThrustOverMassPlusGravity) {
  // method.md §8: r̈_I = C_IB v̇_B + Ċ_IB v_B = C_IB T/m + g (the ω×v terms cancel). Reference:
  // central difference of ṙ_I = C_IB v_B along an integrated, rotating, thrusting trajectory.
  const Rocket6DoF rocket(asymmetric_parameters());
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d(1, -2, 6), Vector3d(0.4, -0.3, -1.0),
                                          tilted_attitude(), Vector3d(0.7, -0.4, 0.9));
  const ThrustLaw thrust = [](double t, const State&) { return growing_rotating_thrust(t); };
  const auto r_dot = [](const State& x) {
    return Vector3d(hm::dcm(x.segment<4>(kQ)) * x.segment<3>(kV));
  };
  const double h = 2.5e-4;  // truncation ~h²·r⁗/6 and integration error/h both ≲ 1e-7 here
  for (double tc : {0.5, 1.3, 2.2}) {
    const State before = propagate(rocket, x0, tc - h, thrust);
    const State at = propagate(rocket, x0, tc, thrust);
    const State after = propagate(rocket, x0, tc + h, thrust);
    const Vector3d r_ddot_fd = (r_dot(after) - r_dot(before)) / (2.0 * h);
    const Vector3d r_ddot =
        hm::dcm(at.segment<4>(kQ)) * thrust(tc, at) / at(kM) + rocket.parameters().g_I;
    EXPECT_LT((r_ddot_fd - r_ddot).norm(), 2e-7) << "t = " << tc;  // measured ≤ 4e-8
  }
}

TEST(Rocket6DoFPhysics, TorqueFreeBodyConservesAngularMomentumAndEnergy) {
  // T = 0: ω̇ = −J⁻¹(ω × Jω) conserves ‖Jω‖ and ½ωᵀJω (Euler's equations).
  const Rocket6DoF rocket(asymmetric_parameters());
  const Eigen::Matrix3d J = rocket.parameters().J;
  const Vector3d w0(1.0, 0.3, -0.7);
  const State x0 =
      Rocket6DoF::make_state(2.0, Vector3d::Zero(), Vector3d::Zero(), tilted_attitude(), w0);
  const double h0 = (J * w0).norm(), e0 = 0.5 * w0.dot(J * w0);
  for (double t1 : {1.0, 7.0, 20.0}) {
    const State x =
        propagate(rocket, x0, t1, [](double, const State&) { return Vector3d::Zero(); });
    const Vector3d w = x.segment<3>(kW);
    EXPECT_NEAR((J * w).norm(), h0, 1e-11 * h0) << "t = " << t1;
    EXPECT_NEAR(0.5 * w.dot(J * w), e0, 1e-11 * e0) << "t = " << t1;
    EXPECT_GT((w - w0).norm(), 1e-3) << "ω must actually change for the test to mean anything";
  }
}

TEST(Rocket6DoFPhysics, TorqueFreeBodyKeepsInertialAngularMomentumVectorFixed) {
  // C_IB J ω is constant in the inertial frame: this ties the attitude kinematics q̇ = ½Ξω to
  // the rate dynamics (a wrong sign or frame in either breaks it).
  const Rocket6DoF rocket(asymmetric_parameters());
  const Eigen::Matrix3d J = rocket.parameters().J;
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d::Zero(), Vector3d::Zero(),
                                          tilted_attitude(), Vector3d(1.0, 0.3, -0.7));
  const auto h_inertial = [&](const State& x) {
    return Vector3d(hm::dcm(x.segment<4>(kQ)) * J * x.segment<3>(kW));
  };
  const Vector3d h0 = h_inertial(x0);
  const State x =
      propagate(rocket, x0, 10.0, [](double, const State&) { return Vector3d::Zero(); });
  EXPECT_LT((h_inertial(x) - h0).norm(), 1e-10 * h0.norm());
}

TEST(Rocket6DoFPhysics, OffsetThrustSpinsUpAboutPitchAxisAsAnalytic) {
  // Isotropic J, ω0 = 0, constant T: torque τ = r_T × T is constant and ω ∥ τ, so
  // ω(t) = J⁻¹τ t and the attitude is a rotation about τ̂ by ½‖J⁻¹τ‖t².
  const Rocket6DoF rocket;  // J = 0.01 I, r_T = (0, 0, −0.01)
  const Vector3d T(0.2, 0.0, 1.0);
  const Vector3d tau = rocket.parameters().r_T.cross(T);
  const Vector3d w_dot = rocket.inertia_inverse() * tau;
  const Vector4d q0 = tilted_attitude();
  const State x0 =
      Rocket6DoF::make_state(2.0, Vector3d::Zero(), Vector3d::Zero(), q0, Vector3d::Zero());
  const double t1 = 1.5;
  const State x = propagate(rocket, x0, t1, [&](double, const State&) { return T; });
  EXPECT_LT((x.segment<3>(kW) - w_dot * t1).norm(), 1e-11);
  const Vector4d q_exact =
      hm::product(q0, hm::from_axis_angle(w_dot, 0.5 * w_dot.norm() * t1 * t1));
  EXPECT_LT((x.segment<4>(kQ) - q_exact).norm(), 1e-10);
}

TEST(Rocket6DoFPhysics, RollTorqueSpinsUpAboutBodyZAsAnalytic) {
  // Zero thrust, constant τ_roll, ω0 = 0, J diagonal: ω̇ = (0, 0, τ/J_zz) exactly (no
  // gyroscopic term while ω ∥ e_z), so ω_z(t) = τt/J_zz and the attitude is q0 ⊗ a rotation
  // about body z by ½(τ/J_zz)t²; the mass does not change (no main-engine flow).
  Rocket6DoFParameters p;
  p.J = Vector3d(0.01, 0.02, 0.015).asDiagonal();
  const Rocket6DoF rocket(p);
  const double tau = 2e-3, w_dot = tau / 0.015, t1 = 1.5;
  const Vector4d q0 = tilted_attitude();
  State x = Rocket6DoF::make_state(2.0, Vector3d::Zero(), Vector3d::Zero(), q0, Vector3d::Zero());
  hm::Dopri5Settings s;
  s.rtol = 1e-12;
  s.atol = 1e-13;
  hm::Dopri5<State> ode(Rocket6DoF::kStateDim, s);
  const auto u = Rocket6DoF::make_input(Vector3d::Zero(), tau);
  const auto rhs = [&](double, const State& xs, State& dx) { rocket.dynamics(xs, u, dx); };
  ASSERT_EQ(ode.integrate(rhs, 0.0, t1, x).status, hm::IntegratorStatus::Success);
  EXPECT_LT((x.segment<3>(kW) - Vector3d(0.0, 0.0, w_dot * t1)).norm(), 1e-11);
  const Vector4d q_exact =
      hm::product(q0, hm::from_axis_angle(Vector3d::UnitZ(), 0.5 * w_dot * t1 * t1));
  EXPECT_LT((x.segment<4>(kQ) - q_exact).norm(), 1e-10);
  EXPECT_EQ(x(kM), 2.0);
}

TEST(Rocket6DoFPhysics, QuaternionNormDriftUnderIntegrationIsSmallAndRenormalisable) {
  // q̇ = ½Ξω preserves ‖q‖ exactly; numerically it drifts. Measure the drift without any
  // renormalisation over a long tumbling, thrusting run, for the closed loop's two
  // integrators, then check renormalisation removes it without changing the attitude.
  const Rocket6DoF rocket(asymmetric_parameters());
  const State x0 = Rocket6DoF::make_state(2.0, Vector3d(0, 0, 10), Vector3d(0.2, 0.1, -0.5),
                                          tilted_attitude(), Vector3d(1.5, -0.8, 2.0));
  const ThrustLaw thrust = [](double t, const State&) { return growing_rotating_thrust(0.1 * t); };
  const auto rhs = [&](double t, const State& xs, State& dx) {
    rocket.dynamics(xs, Rocket6DoF::make_input(thrust(t, xs)), dx);
  };
  const double t1 = 30.0;

  hm::Dopri5Settings s;
  s.rtol = 1e-8;
  s.atol = 1e-10;
  hm::Dopri5<State> dopri(Rocket6DoF::kStateDim, s);
  State x = x0;
  ASSERT_EQ(dopri.integrate(rhs, 0.0, t1, x).status, hm::IntegratorStatus::Success);
  const double dopri_drift = std::abs(x.segment<4>(kQ).norm() - 1.0);

  hm::Rk4<State> rk4;
  State y = x0;
  ASSERT_EQ(rk4.integrate(rhs, 0.0, t1, y, 0.01).status, hm::IntegratorStatus::Success);
  const double rk4_drift = std::abs(y.segment<4>(kQ).norm() - 1.0);

  std::printf("quaternion norm drift over t = %.0f: DOPRI5(rtol 1e-8) %.3g, RK4(h 0.01) %.3g\n", t1,
              dopri_drift, rk4_drift);
  RecordProperty("dopri5_norm_drift", std::to_string(dopri_drift));
  RecordProperty("rk4_norm_drift", std::to_string(rk4_drift));
  // Measured 1.3e-8 and 4.0e-7 (|ω| ≈ 2.6 rad/UT, 3000 RK4 steps).
  EXPECT_LT(dopri_drift, 1e-7);
  EXPECT_LT(rk4_drift, 2e-6);

  const Eigen::Matrix3d c_before = hm::dcm(x.segment<4>(kQ)) / x.segment<4>(kQ).squaredNorm();
  EXPECT_NEAR(Rocket6DoF::normalise_attitude(x), dopri_drift, 1e-16);
  EXPECT_NEAR(x.segment<4>(kQ).norm(), 1.0, 1e-15);
  EXPECT_LT((hm::dcm(x.segment<4>(kQ)) - c_before).norm(), 1e-14);
}

}  // namespace
