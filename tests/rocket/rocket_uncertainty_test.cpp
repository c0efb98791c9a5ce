// The rocket flown through uncertainty (docs/scenarios.md §[plant], §[disturbance],
// §[sensing]): empty or default tables change nothing, bit for bit; a steady wind and the
// gusty example scenario still land; the seed alone decides the realisation.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>

#include "allocation_counter.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/models/rocket_landing.hpp"
#include "hoclbf/models/rocket_mismatch.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/plant.hpp"

namespace hoclbf {
namespace {

std::string shipped(const std::string& name) {
  std::ifstream in(std::string(HOCLBF_SCENARIO_DIR) + "/" + name);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

io::Scenario parse(const std::string& text) {
  io::register_rocket6dof_model();
  return io::parse_scenario(text, "test.toml");
}

struct FlownRun {
  io::Scenario sc;
  sim::ClosedLoop loop;
  sim::RunSummary sum;
  explicit FlownRun(const std::string& text) : sc(parse(text)) {
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
    sum = loop.run();
  }
};

template <class M>
bool same_bytes(const M& a, const M& b, Eigen::Index cols) {
  return a.rows() == b.rows() &&
         std::memcmp(a.data(), b.data(),
                     sizeof(double) * static_cast<std::size_t>(a.rows() * cols)) == 0;
}

// Every logged column but the wall time step_us.
void expect_identical_logs(const sim::RunLog& a, const sim::RunLog& b) {
  ASSERT_EQ(a.rows, b.rows);
  const Eigen::Index n = a.rows;
  EXPECT_TRUE(same_bytes(a.time, b.time, 1)) << "time";
  EXPECT_TRUE(same_bytes(a.state, b.state, n)) << "state";
  EXPECT_TRUE(same_bytes(a.input, b.input, n)) << "input";
  EXPECT_TRUE(same_bytes(a.clf, b.clf, n)) << "clf";
  EXPECT_TRUE(same_bytes(a.cbf, b.cbf, n)) << "cbf";
  EXPECT_TRUE(same_bytes(a.delta, b.delta, n)) << "delta";
  EXPECT_TRUE(same_bytes(a.rate, b.rate, n)) << "rate";
  EXPECT_TRUE(same_bytes(a.class_k, b.class_k, n)) << "class_k";
  EXPECT_TRUE(same_bytes(a.distance, b.distance, 1)) << "distance";
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.iterations, b.iterations);
}

const std::string kNominal = "rocket_high_velocity_60deg.toml";

TEST(RocketUncertainty, EmptyTablesLeaveTheRunBitForBitUnchanged) {
  const FlownRun nominal(shipped(kNominal));
  const FlownRun with_tables(shipped(kNominal) + "\n[plant]\n[disturbance]\n[sensing]\n");
  ASSERT_NE(with_tables.sc.parts.disturbance, nullptr);  // built, all zero
  ASSERT_NE(with_tables.sc.parts.sensing, nullptr);
  ASSERT_NE(dynamic_cast<const sim::ModelPlant<models::MismatchedRocket>*>(
                with_tables.sc.parts.plant.get()),
            nullptr);
  EXPECT_EQ(nominal.sum.outcome, sim::Outcome::Landed);
  expect_identical_logs(nominal.loop.log(), with_tables.loop.log());
  EXPECT_EQ(nominal.sum.final_time, with_tables.sum.final_time);
}

TEST(RocketUncertainty, DefaultValuedTablesLeaveTheRunBitForBitUnchanged) {
  const FlownRun nominal(shipped(kNominal));
  const FlownRun with_defaults(
      shipped(kNominal) +
      "\n[plant]\nm_dry = 1.0\nmass_offset = 0.0\nalpha = 0.01\nJ_diag = [0.01, 0.01, 0.01]\n"
      "J_scale = 1.0\nr_T_offset = [0.0, 0.0, 0.0]\nthrust_scale = 1.0\n"
      "thrust_misalignment_deg = [0.0, 0.0, 0.0]\ngimbal_bias_deg = [0.0, 0.0]\n"
      "[disturbance.F]\nconstant = [0.0, 0.0, 0.0]\ngust = { intensity = 0.0, time = 1.0 }\n"
      "[disturbance.tau]\nconstant = 0.0\n"
      "[sensing]\nnoise = { r = 0.0, v = 0.0, q = 0.0, omega = 0.0, m = 0.0 }\n"
      "bias = { m = 0.0 }\ndelay_steps = 0\n");
  expect_identical_logs(nominal.loop.log(), with_defaults.loop.log());
}

void report(const char* what, const FlownRun& run) {
  const models::RocketTouchdown td =
      models::rocket_touchdown(run.sum.final_state, Eigen::Vector3d::Zero());
  const io::RocketRunMetrics m =
      io::rocket_run_metrics(run.loop.layout(), run.loop.log(), run.sum, run.loop.settings());
  std::cout << "[ " << what << " ] outcome " << m.outcome << ", t_f " << m.time_of_flight
            << ", fuel " << m.fuel_used << ", landing error " << m.landing_error << ", speed "
            << td.speed << ", tilt " << td.tilt * 180.0 / std::numbers::pi << " deg, |omega| "
            << td.rate << ", min glide margin " << m.min_glide_margin << ", failed steps "
            << m.failed_steps << "\n  " << run.sum.reason << "\n";
}

TEST(RocketUncertainty, ModerateSteadyWindFromTheFileStillLands) {
  const FlownRun run(shipped(kNominal) + "\n[disturbance.F]\nconstant = [0.02, 0.01, 0.0]\n");
  report("steady wind", run);
  EXPECT_EQ(run.sum.outcome, sim::Outcome::Landed) << run.sum.reason;
  for (const auto& m : run.sum.safety) EXPECT_GE(m.at_substeps.value, 0.0) << m.name;
}

TEST(RocketUncertainty, GustyScenarioWithNoiseAndMismatchLands) {
  const FlownRun run(shipped("rocket_gusts_60deg.toml"));
  ASSERT_NE(run.sc.parts.disturbance, nullptr);
  ASSERT_NE(run.sc.parts.sensing, nullptr);
  report("gusts", run);
  EXPECT_EQ(run.sum.outcome, sim::Outcome::Landed) << run.sum.reason;
  for (const auto& m : run.sum.safety) EXPECT_GE(m.at_substeps.value, 0.0) << m.name;
}

TEST(RocketUncertainty, TheSeedAloneDecidesTheRealisation) {
  const FlownRun a(shipped("rocket_gusts_60deg.toml"));
  const FlownRun b(shipped("rocket_gusts_60deg.toml"));
  expect_identical_logs(a.loop.log(), b.loop.log());
  io::Scenario other = parse(shipped("rocket_gusts_60deg.toml"));
  other.seed = 2;
  io::build_uncertainty(other);
  sim::ClosedLoop loop;
  loop.setup(other.parts.view(), other.loop, other.x0);
  const sim::RunSummary sum = loop.run();
  EXPECT_GT((sum.final_state - a.sum.final_state).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(RocketUncertainty, SteppingWithGustsNoiseAndMismatchAllocatesNothing) {
  io::Scenario sc = parse(shipped("rocket_gusts_60deg.toml") + "");
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  hoclbf::testing::AllocationCounter counter;
  for (int k = 0; k < 200 && loop.step(); ++k) {
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_FALSE(loop.finished());
}

}  // namespace
}  // namespace hoclbf
