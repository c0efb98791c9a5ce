// PID planner (docs/method.md §5): s_d = s + K_P e + K_I ∫e + K_D ė, quaternion handling.
#include "hoclbf/control/planner.hpp"

#include <gtest/gtest.h>

namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;
using hoclbf::control::PidGains;
using hoclbf::control::PidPlanner;

TEST(PidPlanner, DefaultGainsGiveTheTarget) {
  PidPlanner p(3, {});
  VectorXd s_d(3);
  p.desired(0.0, Vector3d(1, 2, 3), Vector3d(-1, 0, 4), s_d);
  EXPECT_TRUE(s_d.isApprox(Vector3d(-1, 0, 4)));
}

TEST(PidPlanner, ProportionalIntegralDerivativeTermsAccumulateByHand) {
  // Scalar: s_f = 1; s = 0 at t = 0, s = 0.5 at t = 0.1 → e = 1, then 0.5.
  // t = 0.1: ∫e = 0.1·0.5 = 0.05, ė = (0.5 − 1)/0.1 = −5.
  PidPlanner p(1, {.kp = 0.5, .ki = 2.0, .kd = 0.1});
  VectorXd s_d(1), s(1), sf = VectorXd::Ones(1);
  s << 0.0;
  p.desired(0.0, s, sf, s_d);
  EXPECT_DOUBLE_EQ(s_d(0), 0.5);
  s << 0.5;
  p.desired(0.1, s, sf, s_d);
  EXPECT_NEAR(s_d(0), 0.5 + 0.5 * 0.5 + 2.0 * 0.05 + 0.1 * (-5.0), 1e-14);
}

TEST(PidPlanner, ResetForgetsIntegralAndPreviousError) {
  PidPlanner p(1, {.kp = 1.0, .ki = 1.0, .kd = 1.0});
  VectorXd s_d(1), s = VectorXd::Zero(1), sf = VectorXd::Ones(1);
  p.desired(0.0, s, sf, s_d);
  p.desired(1.0, s, sf, s_d);
  EXPECT_DOUBLE_EQ(p.integral()(0), 1.0);
  p.reset();
  p.desired(2.0, s, sf, s_d);
  EXPECT_DOUBLE_EQ(s_d(0), 1.0);  // as a first call: no integral, no derivative
}

TEST(PidPlanner, QuaternionGroupIsRenormalisedAndOnTheNearHemisphere) {
  PidPlanner p(4, {.kp = 0.5, .ki = 0.0, .kd = 0.0}, true);
  Eigen::Vector4d q(1, 0, 0, 0), qf(0.6, 0, 0, 0.8);
  VectorXd s_d(4);
  p.desired(0.0, q, -qf, s_d);  // −q_f is the same attitude: the planner flips it
  EXPECT_NEAR(s_d.norm(), 1.0, 1e-15);
  EXPECT_GE(s_d.dot(q), 0.0);
  const Eigen::Vector4d expected = (0.5 * q + 0.5 * qf).normalized();
  EXPECT_TRUE(s_d.isApprox(expected, 1e-14));
}

}  // namespace
