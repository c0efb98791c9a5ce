// The rocket controller's pieces: automatic Lie derivatives against the closed forms of
// docs/method.md §8.1-§8.2, allocation-free stepping, setup errors that name the field.
#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "allocation_counter.hpp"
#include "hoclbf/control/lie_derivatives.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"

namespace {

using namespace hoclbf;
using models::Rocket6DoF;

// A generic state: tilted, spinning, moving, off the cone axis.
Eigen::VectorXd sample_state() {
  Eigen::Vector4d q(0.95, 0.12, -0.2, 0.05);
  q.normalize();
  return Rocket6DoF::make_state(1.7, Eigen::Vector3d(1.2, -0.7, 3.1),
                                Eigen::Vector3d(0.3, -0.4, -1.1), q,
                                Eigen::Vector3d(0.2, -0.1, 0.05));
}

TEST(RocketDerivatives, GlideSlopeHocbfMatchesClosedForm) {
  models::RocketHoclbfSettings s;
  s.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
  const Rocket6DoF model(s.vehicle);
  const control::System sys = models::rocket_system(model);
  const auto cbfs = models::rocket_cbfs(s, true);
  const control::CbfSpec& glide = cbfs[models::RocketController::kCbfGlideSlope];
  control::LieDerivativeEngine eng(sys);
  const Eigen::VectorXd x = sample_state();
  eng.set_state(x);
  control::LieDerivatives d(2, 4);
  eng.evaluate(glide.h, d);
  // method.md §8.2: ḣ = 2rᵀMṙ, ḧ = 2ṙᵀMṙ + 2rᵀM(C_IB T/m + g).
  const double k = 1.0 / std::pow(std::tan(s.vehicle.glide_slope), 2);
  const Eigen::Matrix3d M = Eigen::Vector3d(-k, -k, 1.0).asDiagonal();
  const Eigen::Vector3d r = x.segment<3>(1);
  const Eigen::Matrix3d C = math::dcm(Eigen::Vector4d(x.segment<4>(7)));
  const Eigen::Vector3d r_dot = C * x.segment<3>(4);
  EXPECT_NEAR(d.psi(0), r.dot(M * r), 1e-10);
  EXPECT_NEAR(d.psi(1), 2.0 * r.dot(M * r_dot), 1e-10);
  EXPECT_NEAR(d.a0, 2.0 * r_dot.dot(M * r_dot) + 2.0 * r.dot(M * s.vehicle.g_I), 1e-10);
  const Eigen::Vector3d aT = 2.0 * (C.transpose() * (M * r)) / x(0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.a(i), aT(i), 1e-10) << "T_" << i;
  EXPECT_NEAR(d.a(3), 0.0, 1e-12);  // no ‖T‖ dependence
}

TEST(RocketDerivatives, PositionHoclfMatchesClosedForm) {
  models::RocketHoclbfSettings s;
  const Rocket6DoF model(s.vehicle);
  const control::System sys = models::rocket_system(model);
  const Eigen::Vector3d r_d(0.4, 0.1, -0.2);
  const control::ScalarField V([r_d](const auto& x) {
    using S = typename std::remove_cvref_t<decltype(x)>::Scalar;
    S v(0.0);
    for (int i = 0; i < 3; ++i) v += 0.5 * (x(1 + i) - r_d(i)) * (x(1 + i) - r_d(i));
    return v;
  });
  control::LieDerivativeEngine eng(sys);
  const Eigen::VectorXd x = sample_state();
  eng.set_state(x);
  control::LieDerivatives d(2, 4);
  eng.evaluate(V, d);
  // method.md §8.1: V̇ = eᵀṙ, V̈ = ‖ṙ‖² + eᵀ(C_IB T/m + g).
  const Eigen::Vector3d e = x.segment<3>(1) - r_d;
  const Eigen::Matrix3d C = math::dcm(Eigen::Vector4d(x.segment<4>(7)));
  const Eigen::Vector3d r_dot = C * x.segment<3>(4);
  EXPECT_NEAR(d.psi(1), e.dot(r_dot), 1e-10);
  EXPECT_NEAR(d.a0, r_dot.squaredNorm() + e.dot(s.vehicle.g_I), 1e-10);
  const Eigen::Vector3d aT = C.transpose() * e / x(0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.a(i), aT(i), 1e-10) << "T_" << i;
}

TEST(RocketDerivatives, DryMassCbfHasNegativeThrustNormCoefficient) {
  models::RocketHoclbfSettings s;
  const Rocket6DoF model(s.vehicle);
  const control::System sys = models::rocket_system(model);  // the engine keeps a pointer
  control::LieDerivativeEngine eng(sys);
  const auto cbfs = models::rocket_cbfs(s, false);
  const Eigen::VectorXd x = sample_state();
  eng.set_state(x);
  control::LieDerivatives d(1, 4);
  eng.evaluate(cbfs[models::RocketController::kCbfDryMass].h, d);
  // method.md §8.2: ḣ = −α‖T‖ — concave in T, as a ≥ row needs (Theorem 1).
  EXPECT_NEAR(d.psi(0), x(0) - s.vehicle.m_dry, 1e-12);
  EXPECT_NEAR(d.a(3), -s.vehicle.alpha, 1e-12);
  EXPECT_NEAR(d.a.head<3>().norm(), 0.0, 1e-12);
}

TEST(RocketGuidance, AttitudeTargetPointsBodyZAlongDesiredThrustAndKeepsRoll) {
  models::RocketHoclbfSettings s;
  const Eigen::VectorXd x = sample_state();
  models::RocketController ctrl(s, x);
  models::RocketGuidanceOutput g;
  ctrl.guidance(x, g);
  const Eigen::Matrix3d Cd = math::dcm(g.q_d);
  EXPECT_LT((Cd.col(2) - g.thrust_I.normalized()).norm(), 1e-12);
  // Same twist about body z as q (swing-twist decomposition q = swing ⊗ twist): the
  // uncontrollable roll is kept, not commanded.
  const Eigen::Vector4d q = x.segment<4>(7);
  const Eigen::Vector2d twist_q = Eigen::Vector2d(q(0), q(3)).normalized();
  const Eigen::Vector2d twist_d = Eigen::Vector2d(g.q_d(0), g.q_d(3)).normalized();
  EXPECT_LT((twist_q - twist_d).norm(), 1e-12);
  EXPECT_NEAR(g.omega_d(2), 0.0, 0.0);
  EXPECT_LE(std::acos(g.thrust_I.normalized()(2)), s.guidance.tilt_max + 1e-12);
}

TEST(RocketController, StepAllocatesNothing) {
  models::RocketHoclbfSettings s;
  s.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
  Eigen::VectorXd x =
      Rocket6DoF::make_state(2.0, Eigen::Vector3d(3, 3, 4), Eigen::Vector3d(0, 0, -1.5),
                             Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector3d::Zero());
  models::RocketController ctrl(s, x);
  ctrl.step(0.0, x);  // warm
  hoclbf::testing::AllocationCounter counter;
  for (int k = 1; k < 20; ++k) {
    x(3) -= 0.01;
    ctrl.step(0.02 * k, x);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(control::is_solved(ctrl.active().result().status));
}

TEST(RocketController, BadSettingNamesTheField) {
  models::RocketHoclbfSettings s;
  s.glide_slope.p_max = {6.0};
  try {
    models::validate(s);
    FAIL() << "no error";
  } catch (const control::SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("glide_slope.p_max"), std::string::npos) << e.what();
  }
}

TEST(RocketScenarioFile, UnknownKeyIsNamedWithFileAndLine) {
  const std::string text =
      "[scenario]\nname = \"x\"\nmodel = \"rocket6dof\"\n[controller.guidance]\nk_zz = 1.0\n"
      "[initial]\nr = [1.0, 1.0, 3.0]\nv = [0.0, 0.0, 0.0]\n";
  try {
    io::parse_rocket_scenario(text, "bad.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.toml:5"), std::string::npos) << m;
    EXPECT_NE(m.find("k_zz"), std::string::npos) << m;
  }
}

TEST(RocketScenarioFile, EveryControllerNumberComesFromTheFile) {
  const io::RocketScenario sc =
      io::load_rocket_scenario(std::string(HOCLBF_SCENARIO_DIR) + "/rocket_szmuk_70deg.toml");
  EXPECT_NEAR(sc.settings.vehicle.glide_slope, 70.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(sc.x0(1), 4.0);
  EXPECT_EQ(sc.x0(5), -2.0);
  EXPECT_EQ(sc.settings.rate.delta_weight, 1e4);
  EXPECT_EQ(sc.settings.glide_slope.p_max[1], 2.25);
}

}  // namespace
