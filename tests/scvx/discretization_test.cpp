// The FOH discretisation (docs/method.md §10, docs/scvx.md §2) against independent checks:
// the AD Jacobians against central finite differences of the model, and the discrete
// matrices against the difference of two nonlinear propagations (the error of the affine
// model must be second-order small in the perturbation).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "allocation_counter.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;
using hoclbf::models::Rocket6DoF;

// A non-trivial reference: tilted, spinning, with a thrust that changes across the interval.
struct Reference {
  Eigen::MatrixXd X, U;
  double sigma = 3.0;
};

Reference make_reference(int K) {
  Reference ref;
  ref.X.resize(kNx, K);
  ref.U.resize(kNu, K);
  Eigen::Vector4d q(0.95, 0.2, -0.15, 0.05);
  q.normalize();
  for (int k = 0; k < K; ++k) {
    const double s = static_cast<double>(k) / (K - 1);
    ref.X.col(k) = Rocket6DoF::make_state(2.0 - 0.3 * s, {4.0 - 3 * s, 0.5 * s, 4.0 - 3.5 * s},
                                          {-1.0, -2.0 + s, -0.5}, q, {0.2, -0.3 + s, 0.1});
    ref.U.col(k) = Eigen::Vector4d(0.3 * std::sin(3.0 * s), -0.2 + 0.4 * s, 2.0 + s,
                                   1.5e-3 * std::cos(2.0 * s));
  }
  return ref;
}

StateVector sample_state() {
  return Rocket6DoF::make_state(1.7, {1.0, -2.0, 3.0}, {0.3, -0.4, -1.0},
                                Eigen::Vector4d(0.9, 0.3, -0.2, 0.1).normalized(),
                                {0.4, -0.2, 0.3});
}

void expect_jacobians_match_finite_differences(VelocityFrame frame) {
  const Rocket6DoF model;
  const StateVector x = to_frame(frame, sample_state());
  const InputVector u(0.4, -0.3, 2.5, 1e-3);
  StateVector f;
  StateMatrix fx;
  InputMatrix fu;
  rocket_jacobians(model, frame, x, u, f, fx, fu);
  EXPECT_LT((f - frame_dynamics(model, frame, x, u)).norm(), 1e-14);
  const double h = 1e-6;
  for (int j = 0; j < kNx; ++j) {
    StateVector xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    const StateVector fd =
        (frame_dynamics(model, frame, xp, u) - frame_dynamics(model, frame, xm, u)) / (2 * h);
    EXPECT_LT((fd - fx.col(j)).cwiseAbs().maxCoeff(), 1e-7) << "state column " << j;
  }
  for (int j = 0; j < kNu; ++j) {
    InputVector up = u, um = u;
    up(j) += h;
    um(j) -= h;
    const StateVector fd =
        (frame_dynamics(model, frame, x, up) - frame_dynamics(model, frame, x, um)) / (2 * h);
    EXPECT_LT((fd - fu.col(j)).cwiseAbs().maxCoeff(), 1e-7) << "input column " << j;
  }
}

TEST(ScvxDiscretization, BodyFrameJacobiansMatchCentralFiniteDifferences) {
  expect_jacobians_match_finite_differences(VelocityFrame::Body);
}

TEST(ScvxDiscretization, InertialFrameJacobiansMatchCentralFiniteDifferences) {
  expect_jacobians_match_finite_differences(VelocityFrame::Inertial);
}

TEST(ScvxDiscretization, InertialCoordinatesRoundTrip) {
  const StateVector x = sample_state();
  const StateVector xi = to_frame(VelocityFrame::Inertial, x);
  EXPECT_LT((from_frame(VelocityFrame::Inertial, xi) - x).norm(), 1e-14);
  // v_I = C_IB v_B rotates without changing the speed.
  EXPECT_NEAR(xi.segment<3>(Rocket6DoF::kVelocity).norm(),
              x.segment<3>(Rocket6DoF::kVelocity).norm(), 1e-14);
  EXPECT_GT((xi - x).norm(), 0.1);
}

TEST(ScvxDiscretization, InertialFrameDynamicsAreTheTimeDerivativeOfTheModelsInertialVelocity) {
  // Independent of the chain-rule code: integrate the MODEL (body velocity) a short time
  // both ways and difference v_I(t) = C_IB(q(t)) v_B(t) centrally.
  const Rocket6DoF model;
  const StateVector x = sample_state();
  const InputVector u(0.4, -0.3, 2.5, 1e-3);
  const double h = 1e-4;
  auto rhs = [&](double, const StateVector& xs, StateVector& dx) { model.dynamics(xs, u, dx); };
  hoclbf::math::Rk4<StateVector> rk4;
  StateVector xp = x;
  rk4.step(rhs, 0.0, xp, h);
  auto rhs_back = [&](double, const StateVector& xs, StateVector& dx) {
    model.dynamics(xs, u, dx);
    dx = -dx;
  };
  StateVector xm = x;
  rk4.step(rhs_back, 0.0, xm, h);
  const StateVector fd =
      (to_frame(VelocityFrame::Inertial, xp) - to_frame(VelocityFrame::Inertial, xm)) / (2 * h);
  const StateVector f =
      frame_dynamics(model, VelocityFrame::Inertial, to_frame(VelocityFrame::Inertial, x), u);
  EXPECT_LT((fd - f).cwiseAbs().maxCoeff(), 1e-7);
  // r̈ = C_IB T/m + g (method.md §8): the inertial velocity derivative in closed form.
  const Eigen::Vector3d a =
      hoclbf::math::dcm(Eigen::Vector4d(x.segment<4>(7))) * u.head<3>() / x(0) +
      model.parameters().g_I;
  EXPECT_LT((f.segment<3>(Rocket6DoF::kVelocity) - a).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ScvxDiscretization, AffineModelReproducesThePropagatedReference) {
  const Reference ref = make_reference(6);
  Discretization disc(Rocket6DoF{}, 6, 6);
  disc.compute(ref.X, ref.U, ref.sigma);
  for (int k = 0; k + 1 < 6; ++k) {
    const StateVector lin = disc.A(k) * ref.X.col(k) + disc.Bm(k) * ref.U.col(k) +
                            disc.Bp(k) * ref.U.col(k + 1) + disc.S(k) * ref.sigma + disc.z(k);
    const StateVector nl = disc.propagate(ref.X.col(k), ref.U.col(k), ref.U.col(k + 1), ref.sigma);
    EXPECT_LT((lin - nl).cwiseAbs().maxCoeff(), 1e-12) << "interval " << k;
    EXPECT_LT((disc.propagated(k) - nl).cwiseAbs().maxCoeff(), 1e-12) << "interval " << k;
  }
}

void expect_second_order_linearisation(VelocityFrame frame) {
  const int K = 6;
  Reference ref = make_reference(K);
  for (int k = 0; k < K; ++k) ref.X.col(k) = to_frame(frame, StateVector(ref.X.col(k)));
  Discretization disc(Rocket6DoF{}, K, 8, frame);
  disc.compute(ref.X, ref.U, ref.sigma);
  std::mt19937 gen(7);
  std::normal_distribution<double> n01;
  for (int k = 0; k + 1 < K; ++k) {
    StateVector dx;
    InputVector du0, du1;
    for (int i = 0; i < kNx; ++i) dx(i) = n01(gen);
    for (int i = 0; i < kNu; ++i) du0(i) = n01(gen), du1(i) = n01(gen);
    const double ds = n01(gen);
    const StateVector base =
        disc.propagate(ref.X.col(k), ref.U.col(k), ref.U.col(k + 1), ref.sigma);
    double err[2];
    for (int e = 0; e < 2; ++e) {
      const double eps = e == 0 ? 1e-3 : 5e-4;
      const StateVector nl = disc.propagate(ref.X.col(k) + eps * dx, ref.U.col(k) + eps * du0,
                                            ref.U.col(k + 1) + eps * du1, ref.sigma + eps * ds) -
                             base;
      const StateVector lin =
          eps * (disc.A(k) * dx + disc.Bm(k) * du0 + disc.Bp(k) * du1 + disc.S(k) * ds);
      err[e] = (nl - lin).cwiseAbs().maxCoeff();
      // Second order: tiny against the first-order change itself.
      EXPECT_LT(err[e], 1e-2 * lin.cwiseAbs().maxCoeff()) << "interval " << k << " eps " << eps;
    }
    // Halving ε quarters a second-order error (ratio 4, allow 3–5).
    EXPECT_GT(err[0] / err[1], 3.0) << "interval " << k;
    EXPECT_LT(err[0] / err[1], 5.0) << "interval " << k;
  }
}

TEST(ScvxDiscretization, BodyFrameLinearisationErrorIsSecondOrder) {
  expect_second_order_linearisation(VelocityFrame::Body);
}

TEST(ScvxDiscretization, InertialFrameLinearisationErrorIsSecondOrder) {
  expect_second_order_linearisation(VelocityFrame::Inertial);
}

TEST(ScvxDiscretization, InputMatricesWeightTheCurrentAndNextInputCorrectly) {
  // Perturbing only the current input u_k moves x_{k+1} by B⁻ δu, only the next one by B⁺ δu
  // (first order); the two differ, so a swapped FOH weighting cannot pass.
  const int K = 4;
  const Reference ref = make_reference(K);
  Discretization disc(Rocket6DoF{}, K, 8);
  disc.compute(ref.X, ref.U, ref.sigma);
  const double eps = 1e-6;
  for (int j = 0; j < kNu; ++j) {
    InputVector du = InputVector::Zero();
    du(j) = eps;
    // Central differences: the flow is strongly curved in the roll torque (ω̇_z = τ/J_zz).
    const auto flow = [&](const InputVector& u1, const InputVector& u2) {
      return disc.propagate(ref.X.col(1), u1, u2, ref.sigma);
    };
    const StateVector d_cur =
        (flow(ref.U.col(1) + du, ref.U.col(2)) - flow(ref.U.col(1) - du, ref.U.col(2))) / (2 * eps);
    const StateVector d_next =
        (flow(ref.U.col(1), ref.U.col(2) + du) - flow(ref.U.col(1), ref.U.col(2) - du)) / (2 * eps);
    const double tol = 1e-5;
    EXPECT_LT((d_cur - disc.Bm(1).col(j)).cwiseAbs().maxCoeff(), tol) << "column " << j;
    EXPECT_LT((d_next - disc.Bp(1).col(j)).cwiseAbs().maxCoeff(), tol) << "column " << j;
    EXPECT_GT((disc.Bm(1).col(j) - disc.Bp(1).col(j)).norm(), 1e-4) << "column " << j;
  }
}

TEST(ScvxDiscretization, ComputeAllocatesNothing) {
  const Reference ref = make_reference(10);
  Discretization disc(Rocket6DoF{}, 10, 4);
  disc.compute(ref.X, ref.U, ref.sigma);
  hoclbf::testing::AllocationCounter counter;
  const double d1 = disc.compute(ref.X, ref.U, ref.sigma);
  const double d2 = disc.defect(ref.X, ref.U, ref.sigma);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_DOUBLE_EQ(d1, d2);
}

}  // namespace
