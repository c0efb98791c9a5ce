// The rocket controller's pieces: automatic Lie derivatives against the closed forms of
// docs/method.md §8.1-§8.2, the guidance as reference source, the glide-slope row switched on
// at the cone, allocation-free stepping, setup errors that name the field, and every
// controller number of a scenario file reaching the controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <any>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "allocation_counter.hpp"
#include "hoclbf/control/lie_derivatives.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "rocket_test_support.hpp"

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
  const auto cbfs = models::rocket_cbfs(s);
  const control::CbfSpec& glide = cbfs[models::kRocketCbfGlideSlope];
  control::LieDerivativeEngine eng(sys);
  const Eigen::VectorXd x = sample_state();
  eng.set_state(x);
  control::LieDerivatives d(2, Rocket6DoF::kAugmentedInputDim);
  eng.evaluate(glide.h, d);
  // method.md §8.2: r̃ = r + d e_z (the apex d = R_g cot γ below the pad),
  // ḣ = 2r̃ᵀMṙ, ḧ = 2ṙᵀMṙ + 2r̃ᵀM(C_IB T/m + g).
  const double k = 1.0 / std::pow(std::tan(s.vehicle.glide_slope), 2);
  const Eigen::Matrix3d M = Eigen::Vector3d(-k, -k, 1.0).asDiagonal();
  const double depth = s.vehicle.glide_slope_ground_radius * std::sqrt(k);
  ASSERT_GT(depth, 0.1);  // the default apex, really below the pad
  const Eigen::Vector3d r = x.segment<3>(1) + Eigen::Vector3d(0.0, 0.0, depth);
  const Eigen::Matrix3d C = math::dcm(Eigen::Vector4d(x.segment<4>(7)));
  const Eigen::Vector3d r_dot = C * x.segment<3>(4);
  EXPECT_NEAR(d.psi(0), r.dot(M * r), 1e-10);
  EXPECT_NEAR(d.psi(1), 2.0 * r.dot(M * r_dot), 1e-10);
  EXPECT_NEAR(d.a0, 2.0 * r_dot.dot(M * r_dot) + 2.0 * r.dot(M * s.vehicle.g_I), 1e-10);
  const Eigen::Vector3d aT = 2.0 * (C.transpose() * (M * r)) / x(0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.a(i), aT(i), 1e-10) << "T_" << i;
  EXPECT_NEAR(d.a(Rocket6DoF::kRollTorque), 0.0, 1e-12);
  EXPECT_NEAR(d.a(Rocket6DoF::kThrustNormColumn), 0.0, 1e-12);  // no ‖T‖ dependence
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
  control::LieDerivatives d(2, Rocket6DoF::kAugmentedInputDim);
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
  const auto cbfs = models::rocket_cbfs(s);
  const Eigen::VectorXd x = sample_state();
  eng.set_state(x);
  control::LieDerivatives d(1, Rocket6DoF::kAugmentedInputDim);
  eng.evaluate(cbfs[models::kRocketCbfDryMass].h, d);
  // method.md §8.2: ḣ = −α‖T‖ — concave in T, as a ≥ row needs (Theorem 1).
  EXPECT_NEAR(d.psi(0), x(0) - s.vehicle.m_dry, 1e-12);
  EXPECT_NEAR(d.a(Rocket6DoF::kThrustNormColumn), -s.vehicle.alpha, 1e-12);
  EXPECT_NEAR(d.a.head<4>().norm(), 0.0, 1e-12);  // neither T nor τ_roll
}

TEST(RocketGuidance, AttitudeTargetPointsBodyZAlongDesiredThrustAndKeepsRoll) {
  models::RocketHoclbfSettings s;
  const Eigen::VectorXd x = sample_state();
  models::RocketGuidanceOutput g;
  models::rocket_guidance(s, x, g);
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

// A state over the pad at height z, tilted by `tilt` about x, spinning at ‖ω‖ = rate about
// y, falling at 0.1.
Eigen::VectorXd terminal_state(double z, double tilt, double rate) {
  const Eigen::Vector4d q(std::cos(tilt / 2.0), std::sin(tilt / 2.0), 0.0, 0.0);
  return Rocket6DoF::make_state(1.5, Eigen::Vector3d(0.03, -0.02, z),
                                Eigen::Vector3d(0.0, 0.0, -0.1), q,
                                Eigen::Vector3d(0.0, rate, 0.0));
}

// The law of docs/rocket.md §3 (Terminal gate), written out: s = clamp(σ − 1, 0, 1) with
// σ = max(‖ω‖/rate, tilt/tilt), w = clamp(2 − z/z_t, 0, 1) (pad at z = 0).
double terminal_gate_reference(const models::RocketTerminalGate& g, double z, double tilt,
                               double rate) {
  const double sigma = std::max(rate / g.rate, tilt / g.tilt);
  return std::clamp(sigma - 1.0, 0.0, 1.0) * std::clamp(2.0 - z / g.altitude, 0.0, 1.0);
}

TEST(RocketTerminalGate, GateFollowsTheRateTiltAndHeightLaw) {
  const models::RocketTerminalGate g;  // z_t = 0.2, rate 0.05, tilt 2.5°
  const Eigen::Vector3d pad = Eigen::Vector3d::Zero();
  const double deg = std::numbers::pi / 180.0;
  struct Case {
    double z, tilt, rate, expected;
  };
  const Case cases[] = {
      {0.15, 1.0 * deg, 0.04, 0.0},    // settled: free descent
      {0.15, 1.0 * deg, 0.10, 1.0},    // ‖ω‖ at 2 × rate: hold
      {0.15, 5.0 * deg, 0.00, 1.0},    // tilt at 2 × tilt: hold
      {0.15, 0.0, 0.075, 0.5},         // ‖ω‖ at 1.5 × rate
      {0.30, 0.0, 0.10, 0.5},          // half-way through the fade-in
      {0.40, 6.0 * deg, 0.20, 0.0},    // above 2 z_t: no gate
      {0.25, 3.75 * deg, 0.06, 0.375}  // tilt dominates (σ = 1.5), w = 0.75
  };
  for (const Case& c : cases) {
    const Eigen::VectorXd x = terminal_state(c.z, c.tilt, c.rate);
    const double got = models::rocket_terminal_gate(g, pad, x);
    EXPECT_NEAR(got, c.expected, 1e-9) << "z " << c.z << " tilt " << c.tilt << " rate " << c.rate;
    EXPECT_NEAR(got, terminal_gate_reference(g, c.z, c.tilt, c.rate), 1e-9);
  }
  models::RocketTerminalGate off = g;
  off.altitude = 0.0;
  EXPECT_EQ(models::rocket_terminal_gate(off, pad, terminal_state(0.15, 0.0, 0.2)), 0.0);
}

// The wait's bound (docs/rocket.md §3): a rocking vehicle below z_t is held fully up to
// T_w of held time, the hold fades over the next T_w while the free thresholds grow toward
// the landing rule's, and from 2 T_w the gate is off.
TEST(RocketTerminalGate, GateHoldsUpToTheWaitBoundAndReleasesAfterTwiceIt) {
  models::RocketTerminalGate g;  // z_t = 0.2, rate 0.05, tilt 2.5°
  g.wait = 4.0;
  const Eigen::Vector3d pad = Eigen::Vector3d::Zero();
  const Eigen::VectorXd rocking = terminal_state(0.15, 0.0, 0.2);  // σ = 4: hold
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 0.0), 1.0);
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 3.99), 1.0);
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 4.0), 1.0);
  // Half-way through the decay (β = 1/2): hold × 1/2, σ / 1.5 = 2.67 still saturates s.
  EXPECT_NEAR(models::rocket_terminal_gate(g, pad, rocking, 6.0), 0.5, 1e-12);
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 8.0), 0.0);
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 100.0), 0.0);
  // Within the landing rule (‖ω‖ = 0.09 < rate_max = 0.1, σ = 1.8): held at first, free
  // once the thresholds have grown past it (1 + β > 1.8) although the hold has not faded.
  const Eigen::VectorXd within = terminal_state(0.15, 0.0, 0.09);
  EXPECT_NEAR(models::rocket_terminal_gate(g, pad, within, 0.0), 0.8, 1e-12);
  EXPECT_NEAR(models::rocket_terminal_gate(g, pad, within, 5.0), 0.75 * (1.8 / 1.25 - 1.0), 1e-12);
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, within, 7.4), 0.0);
  // wait = 0: no bound.
  g.wait = 0.0;
  EXPECT_EQ(models::rocket_terminal_gate(g, pad, rocking, 1e6), 1.0);
}

// The source counts the hold it asked for: a vehicle kept rocking below z_t is held for T_w
// of controller time, then let down, and the count restarts at reset.
TEST(RocketTerminalGate, SourceReleasesAVehicleThatKeepsRockingAfterTheBound) {
  models::RocketHoclbfSettings s;
  s.terminal.wait = 2.0;
  const Eigen::VectorXd rocking = terminal_state(0.12, 0.0, 0.2);  // held (s w = 1)
  control::Controller c = models::make_rocket_controller(s, rocking);
  c.reset(rocking);
  const models::RocketGuidanceSource* src = models::rocket_guidance_source(c);
  ASSERT_NE(src, nullptr);
  const double dt = 0.1;
  double t = 0.0;
  for (; t < 2.0 - 1e-9; t += dt) {
    c.step(t, rocking);
    EXPECT_EQ(src->last().terminal_gate, 1.0) << "t = " << t;
    EXPECT_GT(src->last().v_d(2), 0.0) << "t = " << t;  // climbing back to z_t
  }
  EXPECT_NEAR(src->terminal_waited(), 2.0 - dt, 1e-9);  // the hold of every step but the last
  for (; t < 4.2; t += dt) c.step(t, rocking);
  EXPECT_GE(src->terminal_waited(), 4.0);
  EXPECT_EQ(src->last().terminal_gate, 0.0);
  EXPECT_EQ(src->last().terminal_hold, 1.0);
  EXPECT_LT(src->last().v_d(2), 0.0);  // the guidance's own descent
  c.reset(rocking);
  EXPECT_EQ(src->terminal_waited(), 0.0);
  c.step(0.0, rocking);
  EXPECT_EQ(src->last().terminal_gate, 1.0);
}

TEST(RocketTerminalGate, HeldVehicleClimbsBackToTheGateAltitudeAndSettledOneDescends) {
  models::RocketHoclbfSettings gated;
  models::RocketHoclbfSettings free = gated;
  free.terminal.altitude = 0.0;
  models::RocketGuidanceOutput with_gate, without;
  // Rocking below z_t: the vertical target is the hold −k_z (z − z_t) > 0, not a descent.
  const Eigen::VectorXd rocking = terminal_state(0.12, 0.0, 0.12);
  models::rocket_guidance(gated, rocking, with_gate);
  models::rocket_guidance(free, rocking, without);
  EXPECT_EQ(with_gate.terminal_gate, 1.0);
  EXPECT_LT(without.v_d(2), 0.0);
  EXPECT_NEAR(with_gate.v_d(2), -gated.guidance.k_z * (0.12 - gated.terminal.altitude), 1e-12);
  EXPECT_GT(with_gate.v_d(2), 0.0);
  EXPECT_EQ(with_gate.v_d.head<2>(), without.v_d.head<2>());  // the lateral targets untouched
  // Settled: the guidance's own descent.
  const Eigen::VectorXd settled = terminal_state(0.12, 0.5 * std::numbers::pi / 180.0, 0.01);
  models::rocket_guidance(gated, settled, with_gate);
  models::rocket_guidance(free, settled, without);
  EXPECT_EQ(with_gate.terminal_gate, 0.0);
  EXPECT_EQ(with_gate.v_d, without.v_d);
}

TEST(RocketTerminalGate, BadGateSettingNamesTheField) {
  models::RocketHoclbfSettings s;
  s.terminal.rate = 0.0;
  EXPECT_THROW(
      {
        try {
          models::validate(s);
        } catch (const control::SetupError& e) {
          EXPECT_NE(std::string(e.what()).find("terminal.rate"), std::string::npos) << e.what();
          throw;
        }
      },
      control::SetupError);
}

TEST(RocketController, StepAllocatesNothing) {
  models::RocketHoclbfSettings s;
  s.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
  Eigen::VectorXd x =
      Rocket6DoF::make_state(2.0, Eigen::Vector3d(3, 3, 4), Eigen::Vector3d(0, 0, -1.5),
                             Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector3d::Zero());
  control::Controller ctrl = models::make_rocket_controller(s, x);
  ctrl.step(0.0, x);  // warm
  hoclbf::testing::AllocationCounter counter;
  for (int k = 1; k < 20; ++k) {
    x(3) -= 0.01;
    ctrl.step(0.02 * k, x);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(control::is_solved(ctrl.result().status));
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

// The vehicle outside the 45° cone at r = (3, 3, 4) (h = 16 − 18 < 0), inside it at
// r = (0.5, 0.5, 4), and the rocket controller for that cone.
struct ConeCase {
  models::RocketHoclbfSettings s;
  Eigen::VectorXd outside, inside;
  ConeCase() {
    s.vehicle.glide_slope = std::numbers::pi / 4.0;
    outside = Rocket6DoF::make_state(2.0, Eigen::Vector3d(3, 3, 4), Eigen::Vector3d(0, 0, -1.0),
                                     Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector3d::Zero());
    inside = outside;
    inside.segment<3>(Rocket6DoF::kPosition) = Eigen::Vector3d(0.5, 0.5, 4.0);
  }
};

TEST(RocketGuidanceSource, PublishesTheGuidanceOfTheLatestStep) {
  const ConeCase c;
  control::Controller ctrl = models::make_rocket_controller(c.s, c.outside);
  const models::RocketGuidanceSource* src = models::rocket_guidance_source(ctrl);
  ASSERT_NE(src, nullptr);
  ctrl.step(0.0, c.inside);
  models::RocketGuidanceOutput g;
  models::rocket_guidance(c.s, c.inside, g);
  EXPECT_EQ(src->last().thrust_B, g.thrust_B);
  EXPECT_EQ(src->last().q_d, g.q_d);
  EXPECT_EQ(src->last().v_d, g.v_d);
}

TEST(RocketGlideSlope, RowIsOffOutsideTheConeAndOnFromTheFirstStepInsideForGood) {
  const ConeCase c;
  ASSERT_LT(models::glide_slope_h(c.outside.segment<3>(1), c.s.vehicle), 0.0);
  ASSERT_GT(models::glide_slope_h(c.inside.segment<3>(1), c.s.vehicle), 0.0);
  control::Controller ctrl = models::make_rocket_controller(c.s, c.outside);
  const int k = models::kRocketCbfGlideSlope;
  EXPECT_FALSE(ctrl.cbf_active(k));  // decided from x_nominal, outside
  ctrl.step(0.0, c.outside);
  EXPECT_FALSE(ctrl.cbf_active(k));
  ctrl.step(0.02, c.inside);
  EXPECT_TRUE(ctrl.cbf_active(k));
  ctrl.step(0.04, c.outside);  // back outside: the row stays on (docs/rocket.md §1)
  EXPECT_TRUE(ctrl.cbf_active(k));
  ctrl.reset(c.outside);  // a new run from outside starts with the row off again
  EXPECT_FALSE(ctrl.cbf_active(k));
  ctrl.reset(c.inside);
  EXPECT_TRUE(ctrl.cbf_active(k));
}

TEST(RocketGlideSlope, RowSwitchesOnAtTheFirstStepWhoseStateIsInsideTheCone) {
  // Along the 45° landing (which starts outside the cone), after every control step the row
  // is on exactly when some state so far was inside the cone.
  io::Scenario sc = rocket_test::load("rocket_glide_slope_45deg.toml");
  const control::Controller& ctrl = rocket_test::controller_of(sc);
  const models::Rocket6DoFParameters& vehicle =
      rocket_test::read_file_settings("rocket_glide_slope_45deg.toml").settings.vehicle;
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  bool entered = false;
  Eigen::Index first_inside = -1, seen = 0;
  bool more = true;
  while (more) {
    more = loop.step();
    for (; seen < loop.log().rows; ++seen) {  // the row(s) of this call
      const Eigen::Vector3d r = loop.log().state.col(seen).segment<3>(Rocket6DoF::kPosition);
      if (!entered && models::inside_glide_slope(r, vehicle)) first_inside = seen;
      entered = entered || models::inside_glide_slope(r, vehicle);
      ASSERT_EQ(ctrl.cbf_active(models::kRocketCbfGlideSlope), entered) << "step " << seen;
    }
  }
  EXPECT_GT(first_inside, 0) << "the run must start outside the cone and enter it";
}

TEST(RocketGlideSlope, SwitchedOffRowReportsNaNClassKCoefficients) {
  const ConeCase c;
  control::Controller ctrl = models::make_rocket_controller(c.s, c.outside);
  const int k = models::kRocketCbfGlideSlope;
  const int off = ctrl.layout().cbf_p_offset[static_cast<std::size_t>(k)];
  const control::StepResult& r = ctrl.step(0.0, c.outside);
  ASSERT_TRUE(control::is_solved(r.status)) << r.message;
  EXPECT_TRUE(std::isnan(r.p(off)) && std::isnan(r.p(off + 1)));
  EXPECT_TRUE(std::isnan(r.cbf_margin(k)));
  // The rows that are on report their coefficients.
  EXPECT_TRUE(std::isfinite(r.p(ctrl.layout().cbf_p_offset[models::kRocketCbfDryMass])));
  ctrl.step(0.02, c.inside);
  ASSERT_TRUE(control::is_solved(r.status)) << r.message;
  EXPECT_TRUE(std::isfinite(r.p(off)) && std::isfinite(r.p(off + 1)));
}

TEST(RocketScenarioFile, UnknownKeyIsNamedWithFileAndLine) {
  const std::string text =
      "[scenario]\nname = \"x\"\nmodel = \"rocket6dof\"\n[controller.guidance]\nk_zz = 1.0\n"
      "[initial]\nr = [1.0, 1.0, 3.0]\nv = [0.0, 0.0, 0.0]\n";
  try {
    io::parse_scenario(text, "bad.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.toml:5"), std::string::npos) << m;
    EXPECT_NE(m.find("k_zz"), std::string::npos) << m;
  }
}

// [controller.terminal]: the gate's defaults come from [model.landing] (twice the arrival
// radius, half the rate and tilt thresholds); the keys override them; a bad value names its key.
TEST(RocketScenarioFile, TerminalGateDefaultsFromTheLandingRuleAndKeysOverrideThem) {
  const std::string head = "[scenario]\nname = \"x\"\nmodel = \"rocket6dof\"\n";
  const std::string init =
      "[initial]\nm = 2.0\nr = [1.0, 1.0, 3.0]\nv = [0.0, 0.0, 0.0]\nq = [1.0, 0.0, 0.0, 0.0]\n"
      "omega = [0.0, 0.0, 0.0]\n";
  const double deg = std::numbers::pi / 180.0;
  auto gate_of = [](const io::Scenario& sc) {
    return std::any_cast<const io::RocketModelSettings&>(sc.model_settings).controller.terminal;
  };
  const io::Scenario derived = io::parse_scenario(
      head + "[model.landing]\nstop_epsilon = 0.05\nrate_max = 0.2\ntilt_max_deg = 8.0\n" + init,
      "derived.toml");
  EXPECT_DOUBLE_EQ(gate_of(derived).altitude, 0.1);
  EXPECT_DOUBLE_EQ(gate_of(derived).rate, 0.1);
  EXPECT_NEAR(gate_of(derived).tilt, 4.0 * deg, 1e-15);
  EXPECT_NEAR(gate_of(derived).wait, 4.0 * std::numbers::ln2 / 0.6, 1e-12);  // k_v = 0.6
  const io::Scenario given = io::parse_scenario(
      head + "[controller.terminal]\naltitude = 0.3\nrate = 0.02\ntilt_deg = 1.5\nwait = 3.0\n" +
          init,
      "given.toml");
  EXPECT_DOUBLE_EQ(gate_of(given).altitude, 0.3);
  EXPECT_DOUBLE_EQ(gate_of(given).rate, 0.02);
  EXPECT_NEAR(gate_of(given).tilt, 1.5 * deg, 1e-15);
  EXPECT_DOUBLE_EQ(gate_of(given).wait, 3.0);
  try {
    io::parse_scenario(head + "[controller.terminal]\nrate = 0.0\n" + init, "bad.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.toml:5"), std::string::npos) << m;
    EXPECT_NE(m.find("rate"), std::string::npos) << m;
  }
}

// v → 1.1 v + 0.05: every number moves off its default, order and sign are kept (so bounds
// stay ordered and positive).
double mutate(double v) {
  return 1.1 * v + 0.05;
}

// Applies mutate() to every number (and array of numbers) directly in t; sub-tables are left
// alone. Returns how many numbers changed.
int mutate_numbers(toml::table& t) {
  int changed = 0;
  for (auto&& [key, node] : t) {
    if (auto* f = node.as_floating_point()) {
      *f = mutate(f->get());
      ++changed;
    } else if (auto* a = node.as_array()) {
      for (auto& e : *a) {
        EXPECT_TRUE(e.is_floating_point()) << key.str();
        if (auto* ef = e.as_floating_point()) {
          *ef = mutate(ef->get());
          ++changed;
        }
      }
    } else {
      EXPECT_TRUE(node.is_table() || node.is_string() || node.is_integer()) << key.str();
    }
  }
  return changed;
}

std::string to_text(const toml::table& root) {
  std::ostringstream text;
  text << root;
  return text.str();
}

TEST(RocketScenarioFile, InitialStateComesFromTheFile) {
  io::Scenario sc = rocket_test::load("rocket_szmuk_70deg.toml");
  EXPECT_EQ(sc.x0(1), 4.0);
  EXPECT_EQ(sc.x0(5), -2.0);
}

TEST(RocketScenarioFile, EveryVehicleNumberReachesThePlantAndTheControllersBarriers) {
  // Every number of [model] is changed in the file text; each must arrive in the plant, and
  // m_dry, ω_max and γ in the controller's safety functions.
  const std::string path = rocket_test::scenario_path("rocket_szmuk_70deg.toml");
  toml::table root = toml::parse_file(path);
  const int changed = mutate_numbers(*root["model"].as_table());
  io::Scenario sc = io::parse_scenario(to_text(root), "mutated.toml");
  const auto& P =
      dynamic_cast<const sim::ModelPlant<Rocket6DoF>&>(*sc.parts.plant).model().parameters();
  const toml::table file = toml::parse_file(path);
  const toml::table& m = *file["model"].as_table();
  constexpr double deg = std::numbers::pi / 180.0;
  int checked = 0;
  auto expect = [&](const char* key, double got, double scale = 1.0, int i = -1) {
    const double v = i < 0 ? m[key].value<double>().value() : m[key][i].value<double>().value();
    EXPECT_NEAR(got, scale * mutate(v), 1e-15 * (1.0 + std::abs(got))) << key << " " << i;
    ++checked;
  };
  for (int i = 0; i < 3; ++i) {
    expect("g_I", P.g_I(i), 1.0, i);
    expect("J_diag", P.J(i, i), 1.0, i);
    expect("r_T", P.r_T(i), 1.0, i);
  }
  expect("alpha", P.alpha);
  expect("m_dry", P.m_dry);
  expect("m_wet", P.m_wet);
  expect("T_min", P.T_min);
  expect("T_max", P.T_max);
  expect("gimbal_max_deg", P.gimbal_max, deg);
  expect("omega_max_deg", P.omega_max, deg);
  expect("glide_slope_deg", P.glide_slope, deg);
  expect("roll_torque_max", P.roll_torque_max);
  EXPECT_EQ(checked, changed);

  const auto& cbfs = rocket_test::controller_of(sc).cbfs();
  const Eigen::VectorXd x = sample_state();
  EXPECT_NEAR(cbfs[models::kRocketCbfDryMass].h(x), x(0) - P.m_dry, 1e-15);
  EXPECT_NEAR(cbfs[models::kRocketCbfRate].h(x),
              P.omega_max * P.omega_max - x.segment<3>(Rocket6DoF::kRate).squaredNorm(), 1e-14);
  EXPECT_NEAR(cbfs[models::kRocketCbfGlideSlope].h(x), models::glide_slope_h(x.segment<3>(1), P),
              1e-13);
  EXPECT_GT(std::abs(P.m_dry - 1.0), 0.1);  // really off the defaults
  // ... and τ_max in the controller's input box |τ_roll| ≤ τ_max.
  int roll_rows = 0;
  for (const control::LinearInputLimit& l :
       rocket_test::controller_of(sc).program()->limits().linear)
    if (l.a(Rocket6DoF::kRollTorque) != 0.0) {
      EXPECT_NEAR(l.b, P.roll_torque_max, 1e-18) << l.name;
      ++roll_rows;
    }
  EXPECT_EQ(roll_rows, 2);
}

TEST(RocketScenarioFile, EveryClfCbfAndWeightNumberComesFromTheFile) {
  // Every number of [controller] and of its CLF and CBF tables is changed in the file text;
  // each must arrive in the built controller.
  toml::table root = toml::parse_file(rocket_test::scenario_path("rocket_szmuk_70deg.toml"));
  toml::table& ctl = *root["controller"].as_table();
  int changed = 0;
  for (const char* t : {"position", "velocity", "attitude", "rate"})
    changed += mutate_numbers(*ctl["clf"][t].as_table());
  for (const char* t : {"dry_mass", "rate_limit", "glide_slope"})
    changed += mutate_numbers(*ctl["cbf"][t].as_table());
  changed += mutate_numbers(ctl);  // thrust_weight, roll_torque_weight, tracking_weight
  ctl["solver"].as_table()->insert_or_assign("max_iter", 77);
  io::Scenario sc = io::parse_scenario(to_text(root), "mutated.toml");
  const control::Controller& ctrl = rocket_test::controller_of(sc);

  int checked = 0;
  const toml::table file = toml::parse_file(rocket_test::scenario_path("rocket_szmuk_70deg.toml"));
  const toml::table& orig = *file["controller"].as_table();
  auto expect = [&](const std::string& what, double got, double file_value) {
    EXPECT_DOUBLE_EQ(got, mutate(file_value)) << what;
    ++checked;
  };
  const char* clf_tables[] = {"position", "velocity", "attitude", "rate"};
  const int clf_index[] = {models::kRocketClfPosition, models::kRocketClfVelocity,
                           models::kRocketClfAttitude, models::kRocketClfRate};
  for (int i = 0; i < 4; ++i) {
    const control::ClfSpec& c = ctrl.clfs()[static_cast<std::size_t>(clf_index[i])];
    for (auto&& [key, node] : *orig["clf"][clf_tables[i]].as_table()) {
      const std::string k(key.str());
      const double v = node.value<double>().value();
      const std::string what = std::string(clf_tables[i]) + "." + k;
      if (k == "delta_weight")
        expect(what, c.delta_weight, v);
      else if (k == "rate_reward")
        expect(what, c.hoclbf.rate_reward, v);
      else if (k == "rate_min")
        expect(what, c.hoclbf.rate_min, v);
      else if (k == "rate_max")
        expect(what, c.hoclbf.rate_max, v);
      else if (k == "rate_fixed")
        expect(what, c.base.rate_fixed, v);
      else if (k == "kp")
        expect(what, c.gains.kp, v);
      else if (k == "ki")
        expect(what, c.gains.ki, v);
      else if (k == "kd")
        expect(what, c.gains.kd, v);
      else
        ADD_FAILURE() << "unchecked key " << what;
    }
  }
  const char* cbf_tables[] = {"dry_mass", "rate_limit", "glide_slope"};
  const int cbf_index[] = {models::kRocketCbfDryMass, models::kRocketCbfRate,
                           models::kRocketCbfGlideSlope};
  for (int i = 0; i < 3; ++i) {
    const control::CbfSpec& c = ctrl.cbfs()[static_cast<std::size_t>(cbf_index[i])];
    for (auto&& [key, node] : *orig["cbf"][cbf_tables[i]].as_table()) {
      const std::string k(key.str());
      const std::string what0 = std::string(cbf_tables[i]) + "." + k;
      if (k == "braking" || k == "linear_rate" || k == "decay_scale" ||
          (k == "p_fixed" && c.alpha1)) {
        // Settings of the rocket rather than of the built spec: the braking class-K function
        // is a function, and the base mode's p_fixed is unused by the braking HOCLBF program.
        const models::RocketCbfTuning& g =
            std::any_cast<const io::RocketModelSettings&>(sc.model_settings).controller.glide_slope;
        if (k == "p_fixed") {
          const toml::array& a = *node.as_array();
          ASSERT_EQ(g.p_fixed.size(), a.size()) << what0;
          for (std::size_t j = 0; j < a.size(); ++j)
            expect(what0 + "[" + std::to_string(j) + "]", g.p_fixed[j],
                   a[j].value<double>().value());
        } else {
          expect(what0,
                 k == "braking"       ? g.braking
                 : k == "linear_rate" ? g.linear_rate
                                      : g.decay_scale,
                 node.value<double>().value());
        }
        continue;
      }
      const std::vector<double>* got = k == "reward"    ? &c.hoclbf.reward_k
                                       : k == "p_min"   ? &c.hoclbf.p_min_k
                                       : k == "p_max"   ? &c.hoclbf.p_max_k
                                       : k == "p_fixed" ? &c.base.p_fixed_k
                                                        : nullptr;
      const std::string what = std::string(cbf_tables[i]) + "." + k;
      if (got == nullptr) {
        ADD_FAILURE() << "unchecked key " << what;
        continue;
      }
      if (!node.is_array()) {  // a number: one coefficient (the braking HOCBF)
        ASSERT_EQ(got->size(), 1u) << what;
        expect(what, (*got)[0], node.value<double>().value());
        continue;
      }
      const toml::array& a = *node.as_array();
      ASSERT_EQ(got->size(), a.size()) << what;
      for (std::size_t j = 0; j < a.size(); ++j)
        expect(what + "[" + std::to_string(j) + "]", (*got)[j], a[j].value<double>().value());
    }
  }
  const control::ControllerSettings& cs = ctrl.settings();
  expect("thrust_weight", cs.H(0, 0), orig["thrust_weight"].value<double>().value());
  expect("roll_torque_weight", cs.H(Rocket6DoF::kRollTorque, Rocket6DoF::kRollTorque),
         orig["roll_torque_weight"].value<double>().value());
  expect("tracking_weight", cs.W(0, 0), orig["tracking_weight"].value<double>().value());
  EXPECT_EQ(cs.solver.max_iter, 77);
  EXPECT_EQ(cs.mode, control::Mode::Hoclbf);
  EXPECT_EQ(checked, changed);
  EXPECT_GT(checked, 40);
}

}  // namespace
