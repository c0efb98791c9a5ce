// The glide-slope cone with its apex below the pad (docs/rocket.md §1, "Glide-slope apex
// below the pad"): the cone function against its closed form, the old apex-at-pad cone at
// glide_slope_ground_radius = 0 bit for bit, the key's checks, and the finite-time final
// approach: from the 60° reference start (which drifts off the pad centre near the ground),
// with the arrival stop rule shrunk so that only ground contact ends the run, the vehicle
// touches down inside the pad with h ≥ 0 at every step and sub-step; with the apex at the pad
// it never reaches the ground (h ≥ 0 forbids an off-centre touchdown).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "hoclbf/io/campaign_scvx.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "rocket_test_support.hpp"

namespace {

using namespace hoclbf;
using models::Rocket6DoF;

// The 60° reference file with its [model] glide_slope_deg line followed by `extra_model` and
// its stop_epsilon line replaced by `stop_line`.
std::string sixty_degree_text(const std::string& extra_model, const std::string& stop_line) {
  std::ifstream in(rocket_test::scenario_path("rocket_high_velocity_60deg.toml"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string gamma = "glide_slope_deg = 60.0";
  const auto at = text.find(gamma);
  EXPECT_NE(at, std::string::npos);
  const auto eol = text.find('\n', at);
  text.insert(eol + 1, extra_model);
  const std::string stop = "stop_epsilon = 0.1";
  const auto s = text.find(stop);
  EXPECT_NE(s, std::string::npos);
  text.replace(s, stop.size(), stop_line);
  return text;
}

const sim::SafetyMargin* margin(const sim::RunSummary& sum, const std::string& name) {
  for (const auto& m : sum.safety)
    if (m.name == name) return &m;
  return nullptr;
}

TEST(RocketGlideSlopeApex, ConeFunctionIsTheClosedFormWithTheApexBelowThePad) {
  models::Rocket6DoFParameters p;
  p.glide_slope = 60.0 * std::numbers::pi / 180.0;
  p.glide_slope_ground_radius = 0.2;
  const double d = 0.2 / std::sqrt(3.0);  // R_g cot 60°
  EXPECT_NEAR(models::glide_slope_apex_depth(p), d, 1e-15);
  const Eigen::Vector3d r(0.3, -0.4, 1.2);
  EXPECT_NEAR(models::glide_slope_h(r, p), (1.2 + d) * (1.2 + d) - 0.25 / 3.0, 1e-14);
  // On the ground the cone is the disc of radius R_g: its rim is on the wall.
  EXPECT_NEAR(models::glide_slope_h(Eigen::Vector3d(0.2, 0.0, 0.0), p), 0.0, 1e-15);
  EXPECT_TRUE(models::inside_glide_slope(Eigen::Vector3d(0.19, 0.0, 1e-6), p));
  EXPECT_FALSE(models::inside_glide_slope(Eigen::Vector3d(0.21, 0.0, 1e-6), p));
  // γ = 90° has no cone and no apex.
  p.glide_slope = std::numbers::pi / 2.0;
  EXPECT_EQ(models::glide_slope_apex_depth(p), 0.0);
}

TEST(RocketGlideSlopeApex, ZeroGroundRadiusIsTheApexAtThePadBitForBit) {
  rocket_test::FileSettings file = rocket_test::read_file_settings("rocket_glide_slope_60deg.toml");
  file.settings.vehicle.glide_slope_ground_radius = 0.0;
  const double gamma = file.settings.vehicle.glide_slope;
  const double t = std::tan(gamma);
  const double k = 1.0 / (t * t);
  Eigen::VectorXd x =
      Rocket6DoF::make_state(1.8, Eigen::Vector3d(0.7, -1.3, 2.9), Eigen::Vector3d::Zero(),
                             Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  const double old_h = 2.9 * 2.9 - k * (0.7 * 0.7 + 1.3 * 1.3);
  EXPECT_EQ(models::glide_slope_h(x.segment<3>(Rocket6DoF::kPosition), file.settings.vehicle),
            old_h);
  const auto cbfs = models::rocket_cbfs(file.settings);
  EXPECT_EQ(cbfs[models::kRocketCbfGlideSlope].h(x), old_h);
}

TEST(RocketGlideSlopeApex, DefaultGroundRadiusIsFourTenthsOfThePadAndSharedWithScvx) {
  const io::Scenario sc = io::parse_scenario(sixty_degree_text("", "stop_epsilon = 0.1"), "t.toml");
  const auto& rs = std::any_cast<const io::RocketModelSettings&>(sc.model_settings);
  EXPECT_DOUBLE_EQ(rs.controller.vehicle.glide_slope_ground_radius,
                   models::kGlideSlopeGroundRadiusFraction * rs.landing.pad_radius);
  EXPECT_DOUBLE_EQ(rs.controller.vehicle.glide_slope_ground_radius, 0.2);
  // The SCvx problem of the campaign's viability check flies the same cone.
  const scvx::LandingProblem lp = io::rocket_scvx_problem(rs, sc.x0);
  EXPECT_EQ(lp.vehicle.glide_slope_ground_radius, rs.controller.vehicle.glide_slope_ground_radius);
}

TEST(RocketGlideSlopeApex, GroundRadiusBeyondThePadIsAnErrorNamingFileLineAndKey) {
  try {
    (void)io::parse_scenario(
        sixty_degree_text("glide_slope_ground_radius = 0.6\n", "stop_epsilon = 0.1"), "t.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t.toml:19: model.glide_slope_ground_radius"), std::string::npos) << m;
    EXPECT_NE(m.find("pad_radius = 0.5"), std::string::npos) << m;
  }
}

TEST(RocketGlideSlopeApex, NegativeGroundRadiusIsAnErrorNamingFileLineAndKey) {
  try {
    (void)io::parse_scenario(
        sixty_degree_text("glide_slope_ground_radius = -0.1\n", "stop_epsilon = 0.1"), "t.toml");
    FAIL() << "no error";
  } catch (const io::ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t.toml:19: model.glide_slope_ground_radius"), std::string::npos) << m;
  }
}

// Only ground contact ends these runs (stop_epsilon 1e-3 is never reached first).
sim::RunSummary fly_to_the_ground(const std::string& extra_model, sim::ClosedLoop& loop,
                                  io::Scenario& sc) {
  sc = io::parse_scenario(sixty_degree_text(extra_model, "stop_epsilon = 0.001"), "t.toml");
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  return loop.run();
}

TEST(RocketGlideSlopeApex, OffCentreApproachTouchesDownInFiniteTimeInsideTheCone) {
  io::Scenario sc;
  sim::ClosedLoop loop;
  const sim::RunSummary sum = fly_to_the_ground("", loop, sc);
  ASSERT_EQ(sum.outcome, sim::Outcome::Landed) << sum.reason;
  EXPECT_EQ(sum.event_name, "ground") << sum.reason;
  EXPECT_LT(sum.final_state(Rocket6DoF::kPosition + 2), 1e-9);
  EXPECT_LT(loop.log().time(loop.log().rows - 1), 0.5 * sc.loop.t_max);
  const sim::SafetyMargin* m = margin(sum, "glide_slope");
  ASSERT_NE(m, nullptr);
  EXPECT_GE(m->at_steps.value, 0.0) << "at t = " << m->at_steps.time;
  EXPECT_GE(m->at_substeps.value, 0.0) << "at t = " << m->at_substeps.time;
  // Off the pad centre: an apex at the pad would not have let it down here.
  const auto& rs = std::any_cast<const io::RocketModelSettings&>(sc.model_settings);
  const models::RocketTouchdown td =
      models::rocket_touchdown(sum.final_state, rs.controller.guidance.r_f);
  EXPECT_GT(td.lateral, 0.05);
  EXPECT_LE(td.lateral, rs.controller.vehicle.glide_slope_ground_radius);
}

// With the apex at the pad the cone admits z = 0 only at the pad centre: the run either ends
// airborne at the time limit or by arriving within stop_epsilon of the centre, never by
// ground contact.
TEST(RocketGlideSlopeApex, ApexAtThePadNeverReachesTheGroundFromTheSameStart) {
  io::Scenario sc;
  sim::ClosedLoop loop;
  const sim::RunSummary sum = fly_to_the_ground("glide_slope_ground_radius = 0.0\n", loop, sc);
  EXPECT_NE(sum.event_name, "ground") << sum.reason;
  EXPECT_GT(sum.final_state(Rocket6DoF::kPosition + 2), 0.0);
}

}  // namespace
