// The rocket model's augmented-affine form ẋ = f(x) + B(x)(T, τ_roll, ‖T‖) (docs/method.md §1,
// §8):
// agreement with an independent implementation of §8 built on Eigen::Quaterniond, the
// structure of B, allocation-free evaluation, and differentiation with dual numbers (the
// library's hoclbf::math::Dual and a strict test dual) against finite differences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "../math/dual_for_tests.hpp"
#include "allocation_counter.hpp"
#include "hoclbf/math/autodiff.hpp"
#include "hoclbf/math/integrators.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace {

using hoclbf::models::Rocket6DoF;
using hoclbf::models::Rocket6DoFParameters;
using State = Rocket6DoF::State<double>;
using Input = Rocket6DoF::Input<double>;
using Eigen::Vector3d;
using Eigen::Vector4d;
namespace hm = hoclbf::math;

constexpr int kM = Rocket6DoF::kMass, kR = Rocket6DoF::kPosition, kV = Rocket6DoF::kVelocity,
              kQ = Rocket6DoF::kAttitude, kW = Rocket6DoF::kRate;

Rocket6DoFParameters asymmetric_parameters() {
  Rocket6DoFParameters p;
  p.J << 0.010, 0.001, 0.0, 0.001, 0.020, 0.0, 0.0, 0.0, 0.015;
  p.r_T << 0.001, 0.0, -0.02;
  p.g_I << 0.05, 0.0, -1.0;
  return p;
}

State random_state(std::mt19937& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> mass(1.0, 2.0);
  Vector4d q(n(gen), n(gen), n(gen), n(gen));
  return Rocket6DoF::make_state(mass(gen), Vector3d(n(gen), n(gen), n(gen)),
                                Vector3d(n(gen), n(gen), n(gen)), q / q.norm(),
                                Vector3d(n(gen), n(gen), n(gen)));
}

/// u = (T, τ_roll): a thrust around 2 along body z and a roll torque within ±2e-3.
Input random_input(std::mt19937& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> tau(-2e-3, 2e-3);
  return Rocket6DoF::make_input(Vector3d(n(gen), n(gen), 2.0 + n(gen)), tau(gen));
}

/// method.md §8 written out independently: Eigen's quaternion for C_IB and q ⊗ (0, ω).
State reference_dynamics(const Rocket6DoFParameters& p, const State& x, const Input& u) {
  const Vector3d T = u.head<3>();
  const double tau_roll = u(3);
  const double m = x(kM);
  const Vector3d v = x.segment<3>(kV), w = x.segment<3>(kW);
  const Eigen::Quaterniond q(x(kQ), x(kQ + 1), x(kQ + 2), x(kQ + 3));
  const Eigen::Matrix3d C = q.toRotationMatrix();
  const Eigen::Quaterniond q_dot = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
  State dx;
  dx(kM) = -p.alpha * T.norm();
  dx.segment<3>(kR) = C * v;
  dx.segment<3>(kV) = T / m + C.transpose() * p.g_I - w.cross(v);
  dx.segment<4>(kQ) = 0.5 * Vector4d(q_dot.w(), q_dot.x(), q_dot.y(), q_dot.z());
  dx.segment<3>(kW) =
      p.J.ldlt().solve(p.r_T.cross(T) + Vector3d(0.0, 0.0, tau_roll) - w.cross(p.J * w));
  return dx;
}

TEST(Rocket6DoFStructure, DynamicsMatchesIndependentImplementationOfSection8) {
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(3);
  for (int i = 0; i < 100; ++i) {
    const State x = random_state(gen);
    const Input u = random_input(gen);
    const State ref = reference_dynamics(rocket.parameters(), x, u);
    EXPECT_LT((rocket.dynamics(x, u) - ref).norm(), 1e-12 * (1.0 + ref.norm()));
  }
}

TEST(Rocket6DoFStructure, DriftPlusInputMatrixTimesAugmentedInputEqualsDynamics) {
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(5);
  for (int i = 0; i < 100; ++i) {
    const State x = random_state(gen);
    const Input u = random_input(gen);
    const Rocket6DoF::AugmentedInput<double> w = Rocket6DoF::augmented_input(u);
    EXPECT_EQ(w.head<4>(), u);
    EXPECT_NEAR(w(Rocket6DoF::kThrustNormColumn), u.head<3>().norm(), 1e-15);
    const State affine = rocket.drift(x) + rocket.input_matrix(x) * w;
    EXPECT_LT((affine - rocket.dynamics(x, u)).norm(), 1e-13);
  }
}

TEST(Rocket6DoFStructure, DriftIsDynamicsWithZeroThrust) {
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(7);
  const State x = random_state(gen);
  EXPECT_LT((rocket.drift(x) - reference_dynamics(rocket.parameters(), x, Input::Zero())).norm(),
            1e-13);
}

TEST(Rocket6DoFStructure, InputMatrixHasThrustInVelocityAndRateRowsTorqueInRateRowsNormInMass) {
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(9);
  const State x = random_state(gen);
  const auto B = rocket.input_matrix(x);
  const Rocket6DoFParameters& p = rocket.parameters();
  // Expected blocks from the physics: ∂v̇/∂T = I/m, ∂ω̇/∂T = J⁻¹[r_T×], ∂ω̇/∂τ_roll = J⁻¹e_z,
  // ∂ṁ/∂‖T‖ = −α (the roll torque burns no main-engine propellant).
  Rocket6DoF::InputMatrix<double> expected = Rocket6DoF::InputMatrix<double>::Zero();
  expected.block<3, 3>(kV, 0) = Eigen::Matrix3d::Identity() / x(kM);
  expected.block<3, 3>(kW, 0) = p.J.inverse() * hm::skew(p.r_T);
  expected.block<3, 1>(kW, Rocket6DoF::kRollTorque) = p.J.inverse().col(2);
  expected(kM, Rocket6DoF::kThrustNormColumn) = -p.alpha;
  EXPECT_LT((B - expected).norm(), 1e-12);
}

TEST(Rocket6DoFStructure, DynamicSizedOutputsMatchFixedSizedOnes) {
  // control::System::from_model passes presized VectorXd / MatrixXd (and dual versions).
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(11);
  const State x = random_state(gen);
  const Eigen::VectorXd xd = x;
  Eigen::VectorXd f(14);
  Eigen::MatrixXd B(14, 5);
  rocket.drift(xd, f);
  rocket.input_matrix(xd, B);
  EXPECT_EQ((f - rocket.drift(x)).norm(), 0.0);
  EXPECT_EQ((B - rocket.input_matrix(x)).norm(), 0.0);
}

TEST(Rocket6DoFStructure, EvaluationAllocatesNothing) {
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(13);
  const State x = random_state(gen);
  const Input u = random_input(gen);
  State f, dx;
  Rocket6DoF::InputMatrix<double> B;
  Eigen::VectorXd xd = x, fd(14);
  Eigen::MatrixXd Bd(14, 5);
  using D2 = hm::DualN<2>;
  Eigen::Matrix<D2, 14, 1> x2 = x.cast<D2>(), f2;
  hoclbf::testing::AllocationCounter counter;
  rocket.drift(x, f);
  rocket.input_matrix(x, B);
  rocket.dynamics(x, u, dx);
  rocket.drift(xd, fd);
  rocket.input_matrix(xd, Bd);
  rocket.drift(x2, f2);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_LT((dx - (f + B * Rocket6DoF::augmented_input(u))).norm(), 1e-13);
}

TEST(Rocket6DoFStructure, PropagationWithDormandPrinceAllocatesNothing) {
  // One closed-loop propagation step (zero-order-hold thrust) on the fixed-size state.
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(15);
  State x = random_state(gen);
  const Input u = random_input(gen);
  hm::Dopri5Settings s;
  s.rtol = 1e-9;
  s.atol = 1e-11;
  hm::Dopri5<State> ode(Rocket6DoF::kStateDim, s);
  const auto rhs = [&](double, const State& xs, State& dx) { rocket.dynamics(xs, u, dx); };
  hoclbf::testing::AllocationCounter counter;
  const auto r = ode.integrate(rhs, 0.0, 0.05, x);
  Rocket6DoF::normalise_attitude(x);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(r.status, hm::IntegratorStatus::Success);
  EXPECT_GT(r.accepted_steps, 0);
}

TEST(Rocket6DoFStructure, RollTorqueAloneGivesRollAccelerationTauOverJzzAndNoMassFlow) {
  // Hand computation: at rest with zero thrust and diagonal J, τ_roll about body z gives
  // ω̇ = (0, 0, τ/J_zz) = (0, 0, 1.5e-3 / 0.015) = (0, 0, 0.1); v̇ is gravity alone, ṁ = 0.
  Rocket6DoFParameters p;
  p.J = Eigen::Vector3d(0.01, 0.02, 0.015).asDiagonal();
  const Rocket6DoF rocket(p);
  const State x = Rocket6DoF::make_state(1.5, Vector3d(1.0, 2.0, 3.0), Vector3d::Zero(),
                                         Vector4d(1.0, 0.0, 0.0, 0.0), Vector3d::Zero());
  const State dx = rocket.dynamics(x, Rocket6DoF::make_input(Vector3d::Zero(), 1.5e-3));
  EXPECT_NEAR(dx(kW + 2), 0.1, 1e-15);
  EXPECT_EQ(dx(kW), 0.0);
  EXPECT_EQ(dx(kW + 1), 0.0);
  EXPECT_EQ(dx(kM), 0.0);
  EXPECT_LT((dx.segment<3>(kV) - p.g_I).norm(), 1e-15);
}

TEST(Rocket6DoFStructure, RollTorqueColumnOfInputMatrixIsFiniteDifferenceAndDualOfDynamics) {
  // The augmented-affine B(x) against dynamics() itself in the new column: a central finite
  // difference in τ_roll and the forward-mode dual tangent along e_τ.
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(31);
  using D1 = hm::Dual<double>;
  for (int k = 0; k < 20; ++k) {
    const State x = random_state(gen);
    const Input u = random_input(gen);
    const State column = rocket.input_matrix(x).col(Rocket6DoF::kRollTorque);
    const double h = 1e-4;
    const Input e = Input::Unit(Rocket6DoF::kRollTorque);
    const State fd =
        (rocket.dynamics(x, Input(u + h * e)) - rocket.dynamics(x, Input(u - h * e))) / (2.0 * h);
    EXPECT_LT((column - fd).norm(), 1e-8 * (1.0 + column.norm())) << k;
    Eigen::Matrix<D1, 14, 1> xd = x.cast<D1>();
    Eigen::Matrix<D1, 4, 1> ud;
    for (int i = 0; i < 4; ++i) ud(i) = D1(u(i), e(i));
    const auto dyn = rocket.dynamics(xd, ud);
    for (int i = 0; i < 14; ++i) EXPECT_NEAR(dyn(i).d, column(i), 1e-13) << k << ": " << i;
  }
}

// ---- differentiation with dual numbers ----------------------------------------------------

template <class D>
Eigen::Matrix<D, 14, 1> seed(const State& x, const State& direction) {
  Eigen::Matrix<D, 14, 1> xd;
  for (int i = 0; i < 14; ++i) xd(i) = D(x(i), direction(i));
  return xd;
}

TEST(Rocket6DoFGeneric, StrictDualJacobianOfDriftMatchesCentralDifferences) {
  // The strict test dual has no double mixing and only + − * / sqrt sin cos atan2, so this
  // also proves the model needs nothing more from an AD scalar.
  using hoclbf::test_dual::D1;
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(17);
  const State x = random_state(gen);
  const double h = 1e-6;
  for (int j = 0; j < 14; ++j) {
    const State e = State::Unit(j);
    const auto fd = rocket.drift(seed<D1>(x, e));
    const State column_fd =
        (rocket.drift(State(x + h * e)) - rocket.drift(State(x - h * e))) / (2.0 * h);
    State column_ad;
    for (int i = 0; i < 14; ++i) column_ad(i) = fd(i).der;
    EXPECT_LT((column_ad - column_fd).norm(), 1e-7 * (1.0 + column_fd.norm())) << "column " << j;
  }
}

TEST(Rocket6DoFGeneric, StrictDualDerivativeOfInputMatrixAndDynamicsMatchFiniteDifferences) {
  using hoclbf::test_dual::D1;
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(19);
  const State x = random_state(gen);
  const State dir = random_state(gen);
  const Input u = random_input(gen);
  const double h = 1e-6;
  const auto xd = seed<D1>(x, dir);
  const auto B = rocket.input_matrix(xd);
  // A named type, not auto: the quotient expression refers to the two temporaries and would
  // outlive them (stack-use-after-scope under AddressSanitizer).
  const Rocket6DoF::InputMatrix<double> B_fd =
      (rocket.input_matrix(State(x + h * dir)) - rocket.input_matrix(State(x - h * dir))) /
      (2.0 * h);
  for (int i = 0; i < 14; ++i)
    for (int j = 0; j < 5; ++j) EXPECT_NEAR(B(i, j).der, B_fd(i, j), 1e-7) << i << "," << j;
  Eigen::Matrix<D1, 4, 1> ud;
  for (int i = 0; i < 4; ++i) ud(i) = D1(u(i), 0.0);
  const auto dyn = rocket.dynamics(xd, ud);
  const State dyn_fd =
      (rocket.dynamics(State(x + h * dir), u) - rocket.dynamics(State(x - h * dir), u)) / (2.0 * h);
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(dyn(i).der, dyn_fd(i), 1e-7) << i;
}

TEST(Rocket6DoFGeneric, DualDerivativeOfPositionRateAlongFlowIsThrustOverMassPlusGravity) {
  // Seeding x with ẋ gives d/dt(C_IB v_B) = r̈_I = C_IB T/m + g (method.md §8: the ω×v terms
  // cancel), here through the library's Dual.
  using D1 = hm::Dual<double>;
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(23);
  for (int k = 0; k < 20; ++k) {
    const State x = random_state(gen);
    const Input u = random_input(gen);
    const Vector3d T = u.head<3>();
    const auto xd = seed<D1>(x, rocket.dynamics(x, u));
    const hm::Vec3<D1> r_dot = hm::dcm(xd.segment<4>(kQ)) * xd.segment<3>(kV);
    const Vector3d expected = hm::dcm(x.segment<4>(kQ)) * T / x(kM) + rocket.parameters().g_I;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r_dot(i).d, expected(i), 1e-12);
  }
}

TEST(Rocket6DoFGeneric, NestedDualSecondDirectionalDerivativeOfDriftMatchesFiniteDifference) {
  // d²/ds² f(x + s d) at s = 0 through Dual<Dual<double>> (what nested Lie derivatives use)
  // against the central second difference.
  using D1 = hm::Dual<double>;
  using D2 = hm::Dual<D1>;
  const Rocket6DoF rocket(asymmetric_parameters());
  std::mt19937 gen(29);
  const State x = random_state(gen);
  const State d = 0.5 * random_state(gen);
  Eigen::Matrix<D2, 14, 1> x2;
  for (int i = 0; i < 14; ++i) x2(i) = D2(D1(x(i), d(i)), D1(d(i), 0.0));
  const auto f2 = rocket.drift(x2);
  const double h = 1e-4;
  const State second_fd =
      (rocket.drift(State(x + h * d)) - 2.0 * rocket.drift(x) + rocket.drift(State(x - h * d))) /
      (h * h);
  for (int i = 0; i < 14; ++i) {
    EXPECT_NEAR(f2(i).v.d, f2(i).d.v, 1e-14) << i;  // both first-order tangents agree
    EXPECT_NEAR(f2(i).d.d, second_fd(i), 1e-5 * (1.0 + std::abs(second_fd(i)))) << i;
  }
}

}  // namespace
