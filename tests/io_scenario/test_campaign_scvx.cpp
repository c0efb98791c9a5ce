// SCvx in rocket campaigns (docs/campaigns.md §SCvx): the viability of a start, the open-loop
// playback law against the SCvx result it plays, and one campaign run with the option on.
#include <gtest/gtest.h>

#include <algorithm>

#include <any>
#include <cmath>
#include <string>

#include "allocation_counter.hpp"
#include "hoclbf/io/campaign.hpp"
#include "hoclbf/io/campaign_scvx.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/models/rocket6dof.hpp"
#include "hoclbf/scvx/scvx.hpp"
#include "hoclbf/sim/input_sequence.hpp"

namespace {

using hoclbf::models::Rocket6DoF;
namespace io = hoclbf::io;
namespace scvx = hoclbf::scvx;
namespace sim = hoclbf::sim;

// The paper's 60° start (r0 = (3, 3, 4), v0 = (0, 0, -1.5), upright, m0 = 2), nominal.
const std::string kPaper60 =
    std::string(HOCLBF_SOURCE_DIR) + "/scenarios/rocket_high_velocity_60deg.toml";

const io::RocketModelSettings& rocket(const io::Scenario& sc) {
  return std::any_cast<const io::RocketModelSettings&>(sc.model_settings);
}

TEST(CampaignScvx, ProblemOfThePaper60ScenarioIsTheBuiltInPaper60Case) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  const scvx::LandingProblem p = io::rocket_scvx_problem(rocket(sc), sc.x0);
  const scvx::LandingProblem ref = scvx::paper60_case();  // docs/scvx.md §4
  EXPECT_EQ(p.x_initial, ref.x_initial);
  EXPECT_EQ(p.x_final.segment<13>(1), ref.x_final.segment<13>(1));  // mass is free
  EXPECT_EQ(p.final_fixed, ref.final_fixed);
  EXPECT_DOUBLE_EQ(p.vehicle.glide_slope, ref.vehicle.glide_slope);
  EXPECT_DOUBLE_EQ(p.vehicle.T_max, ref.vehicle.T_max);
  EXPECT_DOUBLE_EQ(p.vehicle.roll_torque_max, ref.vehicle.roll_torque_max);
  EXPECT_DOUBLE_EQ(p.vehicle.glide_slope_ground_radius, ref.vehicle.glide_slope_ground_radius);
}

TEST(CampaignScvx, Paper60StartIsViable) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  scvx::Settings settings;  // as the campaign (src/io/campaign.cpp): the fixed penalty
  settings.trust_region = scvx::TrustRegion::Penalty;
  settings.max_iterations = 15;
  const io::ScvxViability v =
      io::rocket_scvx_viability(io::rocket_scvx_problem(rocket(sc), sc.x0), settings);
  EXPECT_EQ(v.status, scvx::Status::Converged);
  EXPECT_TRUE(v.viable);
  EXPECT_GE(v.node_margin, -io::kViabilityMarginTol);
  EXPECT_LE(v.terminal_error, io::kViabilityTerminalTol);
  // docs/scvx.md §4, paper 60° minimum time with the glide-slope apex 0.2 cot 60° below the
  // pad (docs/rocket.md §1; 6.342 with the apex at the pad).
  EXPECT_NEAR(v.t_f, 6.249, 1e-3);
  ASSERT_TRUE(v.plan_available());
  EXPECT_EQ(v.inputs.rows(), 4);
  EXPECT_EQ(v.inputs.cols(), 50);
}

// Falling at 20 from 4 above the pad: stopping within 4 needs a deceleration of
// 20²/(2·4) = 50, the engine gives at most T_max/m − g = 5/2 − 1 = 1.5 (m ≤ 2). No landing
// exists; SCvx cannot remove its virtual control.
TEST(CampaignScvx, StartFallingTooFastIsNotViable) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  Eigen::VectorXd x0 = sc.x0;
  x0.segment<3>(Rocket6DoF::kVelocity) = Eigen::Vector3d(0.0, 0.0, -20.0);
  const io::ScvxViability v =
      io::rocket_scvx_viability(io::rocket_scvx_problem(rocket(sc), x0), {});
  EXPECT_FALSE(v.viable);
  EXPECT_NE(v.status, scvx::Status::Converged) << v.status_text;
  EXPECT_FALSE(v.plan_available());
}

// Run 59 of scenarios/campaign_dispersed.toml (60° cone, off-axis and drifting toward the wall):
// the fixed-penalty SCvx ends socp_failed, SCvx* lands it (and so does the HOCLBF).
Eigen::VectorXd campaign_run59_start() {
  return Rocket6DoF::make_state(
      1.7035487942477818, Eigen::Vector3d(-4.013334166061965, 4.65936867626626, 4.9607068198410795),
      Eigen::Vector3d(0.6087659426293316, 0.21970562234951488, -1.023086562188831),
      Eigen::Vector4d(0.999994939679927, 0.0015907913492244226, 0.0027549949949594458, 0.0),
      Eigen::Vector3d(-0.07383803831150976, -0.09720760969128539, -0.006990801285464393));
}

TEST(CampaignScvx, StartThePenaltyMethodMissesIsViableThroughScvxStar) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  const scvx::LandingProblem p = io::rocket_scvx_problem(rocket(sc), campaign_run59_start());
  scvx::Settings penalty;
  penalty.trust_region = scvx::TrustRegion::Penalty;
  penalty.max_iterations = 15;
  const io::ScvxViability first = io::rocket_scvx_viability(p, penalty);
  ASSERT_FALSE(first.viable) << "the start no longer needs the second method";
  EXPECT_EQ(first.method, "penalty");
  const io::ScvxViability v = io::rocket_scvx_viability_either(p, 50);
  EXPECT_TRUE(v.viable) << v.status_text;
  EXPECT_EQ(v.status, scvx::Status::Converged);
  EXPECT_EQ(v.method, "augmented_lagrangian");
  EXPECT_GE(v.node_margin, -io::kViabilityMarginTol);
  EXPECT_LE(v.terminal_error, io::kViabilityTerminalTol);
}

TEST(CampaignScvx, StartNeitherMethodLandsReportsThePenaltyRun) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  Eigen::VectorXd x0 = sc.x0;
  x0.segment<3>(Rocket6DoF::kVelocity) = Eigen::Vector3d(0.0, 0.0, -20.0);
  const io::ScvxViability v =
      io::rocket_scvx_viability_either(io::rocket_scvx_problem(rocket(sc), x0), 50);
  EXPECT_FALSE(v.viable);
  EXPECT_EQ(v.method, "penalty");
  EXPECT_FALSE(v.plan_available());
}

TEST(CampaignScvx, InvalidProblemIsNotViableAndSaysWhy) {
  const io::Scenario sc = io::load_scenario(kPaper60);
  Eigen::VectorXd x0 = sc.x0;
  x0(Rocket6DoF::kMass) = 0.5;  // below m_dry = 1
  const io::ScvxViability v =
      io::rocket_scvx_viability(io::rocket_scvx_problem(rocket(sc), x0), {});
  EXPECT_FALSE(v.viable);
  EXPECT_EQ(v.status_text.rfind("invalid_problem: ", 0), 0u) << v.status_text;
}

// The playback law against the SCvx result it plays (the paper 60° plan).
class PlaybackLaw : public ::testing::Test {
 protected:
  void SetUp() override {
    solver.setup(scvx::paper60_case(), {});
    result = &solver.solve();
    ASSERT_EQ(result->status, scvx::Status::Converged);
    nodes = scvx::node_trajectory(*result);
  }
  scvx::Solver solver;
  const scvx::Result* result = nullptr;
  scvx::Trajectory nodes;
};

TEST_F(PlaybackLaw, ReturnsThePlanInputAtEveryNode) {
  sim::InputSequenceLaw law(nodes.t, result->U);
  Eigen::VectorXd u(4);
  for (Eigen::Index k = 0; k < nodes.t.size(); ++k) {
    law.input_at(nodes.t(k), u);
    EXPECT_EQ(u, result->U.col(k)) << "node " << k;
  }
}

TEST_F(PlaybackLaw, FirstOrderHoldInterpolatesBetweenNodes) {
  sim::InputSequenceLaw law(nodes.t, result->U);
  Eigen::VectorXd u(4);
  for (Eigen::Index k = 0; k + 1 < nodes.t.size(); ++k) {
    const double t = nodes.t(k) + 0.25 * (nodes.t(k + 1) - nodes.t(k));
    law.input_at(t, u);
    const Eigen::Vector4d expected = 0.75 * result->U.col(k) + 0.25 * result->U.col(k + 1);
    // Rounding of the two weighted sums only: a few ulps of the inputs' size.
    EXPECT_LE((u - expected).cwiseAbs().maxCoeff(),
              1e-14 * std::max(1.0, expected.cwiseAbs().maxCoeff()))
        << "interval " << k;
  }
}

TEST_F(PlaybackLaw, ZeroOrderHoldKeepsTheNodeInputUntilTheNextNode) {
  sim::InputSequenceLaw law(nodes.t, result->U, {.hold = sim::InputHold::ZeroOrder});
  Eigen::VectorXd u(4);
  for (Eigen::Index k = 0; k + 1 < nodes.t.size(); ++k) {
    law.input_at(nodes.t(k) + 0.9 * (nodes.t(k + 1) - nodes.t(k)), u);
    EXPECT_EQ(u, result->U.col(k)) << "interval " << k;
  }
}

TEST_F(PlaybackLaw, AfterTheLastNodeHoldsTheLastInputOrCutsIt) {
  const Eigen::Index last = nodes.t.size() - 1;
  Eigen::VectorXd u(4);
  sim::InputSequenceLaw hold(nodes.t, result->U);
  hold.input_at(nodes.t(last) + 1.0, u);
  EXPECT_EQ(u, result->U.col(last));
  sim::InputSequenceLaw cut(nodes.t, result->U, {.zero_after_end = true});
  cut.input_at(nodes.t(last), u);
  EXPECT_EQ(u, result->U.col(last));  // the last node itself is still the plan
  cut.input_at(nodes.t(last) + 1e-9, u);
  EXPECT_EQ(u, Eigen::Vector4d::Zero());
  hold.input_at(-1.0, u);
  EXPECT_EQ(u, result->U.col(0));
}

TEST_F(PlaybackLaw, ControlPlaysThePlanAtTheOffsetTimeWithoutAllocating) {
  const double offset = 0.01;
  sim::InputSequenceLaw law(nodes.t, result->U, {.sample_offset = offset});
  Eigen::VectorXd x = Eigen::VectorXd::Zero(14), u(4), expected(4);
  sim::StepReport report;
  law.input_at(nodes.t(7) + offset, expected);
  hoclbf::testing::AllocationCounter counter;
  law.control(nodes.t(7), x, u, report);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(u, expected);
  EXPECT_EQ(report.status, sim::StepStatus::Ok);
}

TEST(PlaybackLawSetup, RejectsTimesThatDoNotIncrease) {
  Eigen::VectorXd t(3);
  t << 0.0, 1.0, 1.0;
  EXPECT_THROW(sim::InputSequenceLaw(t, Eigen::MatrixXd::Zero(4, 3)), std::invalid_argument);
  EXPECT_THROW(
      sim::InputSequenceLaw(Eigen::VectorXd::LinSpaced(3, 0.0, 1.0), Eigen::MatrixXd::Zero(4, 2)),
      std::invalid_argument);
}

// One campaign run of the nominal paper 60° start with the option on: viable, and its plan
// flown open loop through the (nominal) plant lands within every threshold.
TEST(CampaignScvx, NominalPaper60PlanFlownOpenLoopLandsSafely) {
  const io::Campaign c = io::parse_campaign(
      "[campaign]\nscenario = \"" + kPaper60 + "\"\nruns = 1\nscvx = \"open_loop\"\n",
      std::string(HOCLBF_SOURCE_DIR) + "/tests/campaign/data/inline.toml");
  const io::RunResult r = io::run_campaign_run(c, 0, io::KeepRuns::None);
  EXPECT_EQ(r.scvx_status, "converged");
  EXPECT_TRUE(r.viable);
  EXPECT_NEAR(r.scvx_t_f, 6.249, 1e-3);  // as Paper60StartIsViable
  EXPECT_EQ(r.open_loop_outcome, "landed") << r.open_loop_reason;
  EXPECT_TRUE(r.open_loop_safe) << r.open_loop_violated;
  EXPECT_LT(r.open_loop_landing_error, 0.05);
  EXPECT_NEAR(r.open_loop_t_f, r.scvx_t_f, 0.1);
  EXPECT_TRUE(r.safe);  // the controller's row is flown as without the option
}

TEST(CampaignScvx, ModeNamesAreCheckedAtTheirLine) {
  try {
    (void)io::parse_campaign("[campaign]\nscenario = \"" + kPaper60 + "\"\nscvx = \"on\"\n",
                             "c.toml");
    FAIL() << "no error";
  } catch (const io::CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("c.toml:3: campaign.scvx:"), std::string::npos)
        << e.what();
  }
}

TEST(CampaignScvx, ModeNeedsARocketBaseScenario) {
  const io::Campaign c =
      io::parse_campaign("[campaign]\nscenario = \"" + std::string(HOCLBF_SOURCE_DIR) +
                             "/scenarios/example1.toml\"\nscvx = \"viability\"\n",
                         "c.toml");
  try {
    io::precheck_campaign(c);
    FAIL() << "no error";
  } catch (const io::CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("c.toml:3: campaign.scvx: \"viability\" needs a "
                                         "rocket6dof base scenario"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
