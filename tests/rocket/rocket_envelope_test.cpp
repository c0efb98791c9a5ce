// Entry-envelope starts of scripts/envelope_map.py (docs/rocket.md §10) that the glide-slope
// HOCBF with the linear second stage ψ̇₁ + p̃ψ₁ ≥ 0 did not land: held to decay no faster than
// e^{−p_max t}, ψ₁ forced the program to brake h at once through the gimbal's lateral force,
// whose torque turned the body away from the wall (for translation the gimbal is
// non-minimum-phase), and the vehicle accelerated outward along the wall. With the second
// class-K function α₂(ψ₁) = ψ₁ + ψ₁²/ψ_s of the shipped files (decay_scale, docs/method.md
// §3.1) the same starts land inside the cone at every step and RK4 sub-step; with
// decay_scale = 0 they do not (so the tests are about α₂, not about easy starts).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "hoclbf/sim/closed_loop.hpp"
#include "rocket_test_support.hpp"

namespace {

using namespace hoclbf;

// scenarios/rocket_high_velocity_60deg.toml (the envelope maps' HOCLBF file) from r0, v0, with
// the glide-slope table's decay_scale line replaced by `decay_line`.
std::string envelope_start(const std::string& r0, const std::string& v0,
                           const std::string& decay_line) {
  std::ifstream in(rocket_test::scenario_path("rocket_high_velocity_60deg.toml"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  auto replace = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("decay_scale = 5.0", decay_line);
  replace("r = [3.0, 3.0, 4.0]", "r = " + r0);
  replace("v = [0.0, 0.0, -1.5]", "v = " + v0);
  return text;
}

sim::RunSummary fly(const std::string& text) {
  io::Scenario sc = io::parse_scenario(text, "envelope_start.toml");
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  return loop.run();
}

double min_glide_margin(const sim::RunSummary& sum) {
  for (const auto& m : sum.safety)
    if (m.name == "glide_slope") return std::min(m.at_steps.value, m.at_substeps.value);
  ADD_FAILURE() << "no glide_slope safety function";
  return -1.0;
}

// Paper grid r0 = (3, 3, 4), v0 = (1.5, 1.5, −1): closing on the wall while moving outward.
const std::string kOutwardR = "[3.0, 3.0, 4.0]", kOutwardV = "[1.5, 1.5, -1.0]";
// Position grid: 75 % of the cone's radius at z = 3 on the diagonal azimuth, v0 = (0, 0, −1.5).
const std::string kNearWallR = "[2.8617419778090563, 2.8617419778090563, 3.0]",
                  kNearWallV = "[0.0, 0.0, -1.5]";

TEST(RocketEnvelope, OutwardEntryLandsInsideTheConeWithTheQuadraticSecondStage) {
  const sim::RunSummary sum = fly(envelope_start(kOutwardR, kOutwardV, "decay_scale = 5.0"));
  EXPECT_EQ(sum.outcome, sim::Outcome::Landed) << sum.reason;
  EXPECT_GE(min_glide_margin(sum), 0.0);
}

TEST(RocketEnvelope, OutwardEntryWithTheLinearSecondStageLeavesTheCone) {
  const sim::RunSummary sum = fly(envelope_start(kOutwardR, kOutwardV, "decay_scale = 0.0"));
  EXPECT_NE(sum.outcome, sim::Outcome::Landed) << sum.reason;
  EXPECT_LT(min_glide_margin(sum), 0.0);
}

TEST(RocketEnvelope, NearWallEntryLandsInsideTheConeWithTheQuadraticSecondStage) {
  const sim::RunSummary sum = fly(envelope_start(kNearWallR, kNearWallV, "decay_scale = 5.0"));
  EXPECT_EQ(sum.outcome, sim::Outcome::Landed) << sum.reason;
  EXPECT_GE(min_glide_margin(sum), 0.0);
}

// With the linear second stage the near-wall start rides the wall outward and climbs, and is
// still far from the pad at t_max = 40.
TEST(RocketEnvelope, NearWallEntryWithTheLinearSecondStageDoesNotLandInTime) {
  const sim::RunSummary sum = fly(envelope_start(kNearWallR, kNearWallV, "decay_scale = 0.0"));
  EXPECT_EQ(sum.outcome, sim::Outcome::TimeLimit) << sum.reason;
}

TEST(RocketEnvelope, DecayScaleWithoutBrakingIsAnErrorNamingTheKey) {
  std::string text = envelope_start(kOutwardR, kOutwardV, "decay_scale = 5.0");
  const auto at = text.find("braking = 20.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 14, "braking = 0.0");
  const auto lr = text.find("linear_rate = 4.0");  // also needs braking > 0
  ASSERT_NE(lr, std::string::npos);
  text.replace(lr, 17, "");
  try {
    (void)io::parse_scenario(text, "bad.toml");
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("decay_scale"), std::string::npos) << e.what();
  }
}

}  // namespace
