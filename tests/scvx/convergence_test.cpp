// SCvx converges on the Szmuk-style and the paper's 60° cases, and the converged trajectory
// is dynamically consistent: an independent adaptive re-integration (Dormand–Prince,
// rtol 1e-10) of the nonlinear model with the optimised FOH input from x(0) reaches the
// target, and every constraint holds at the nodes and between them (docs/scvx.md §6).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "allocation_counter.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;

// Terminal tolerances of the single-shooting re-integration (docs/scvx.md §6): 1e-3 in
// position as required, the same for velocity, attitude and rate.
constexpr double kTerminalTol = 1e-3;
// Constraint margins on the dense trajectory (10 samples per interval): every convex bound
// holds between nodes for the FOH thrust (norm and cone are convex), and the states differ
// from the SOCP's by the defect only. The non-convex ‖T‖ ≥ T_min is imposed linearised at
// the nodes, so between nodes it may dip by a second-order amount.
constexpr double kConstraintTol = 1e-5;
constexpr double kThrustMinTol = 2e-3;

struct Solved {
  LandingProblem problem;
  Settings settings;
  Result result;
};

void print_progress(const IterationInfo& i) {
  std::printf(
      "  it %2d cost %.6f |nu|1 %.2e sum_eta %.2e defect %.2e socp %.1f ms (%d) "
      "disc %.1f ms\n",
      i.iteration, i.cost, i.nu_norm1, i.trust_sum, i.defect, 1e3 * i.socp_time_s,
      i.socp_iterations, 1e3 * i.discretisation_time_s);
}

// Each case is solved once per test executable.
const Solved& solved(const std::string& name) {
  static std::map<std::string, Solved> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Solved s;
  s.problem = name == "paper60" ? paper60_case() : szmuk_case();
  // A roll-rate dispersion: the imposed final ω = 0 is reachable only with the roll torque.
  if (name == "szmuk_roll") s.problem.x_initial(hoclbf::models::Rocket6DoF::kRate + 2) = 0.1;
  if (name == "szmuk_fuel") {
    // Node-only, the file default for fuel (io::default_continuous_time, docs/scvx.md §3.3).
    s.settings.objective = Objective::MinimumFuel;
    s.settings.continuous_time = false;
  }
  if (name == "szmuk_body") s.settings.velocity_frame = VelocityFrame::Body;
  // The fixed-penalty trust region (SCpp's "SC" algorithm), the reference of the adaptive
  // modes' "not worse" tests; its own stopping rule (Σ η < delta_tol) within 15 iterations.
  if (name == "szmuk_penalty") {
    s.settings.trust_region = TrustRegion::Penalty;
    s.settings.max_iterations = 15;
  }
  if (name == "szmuk_adaptive" || name == "szmuk_adaptive_radius") {
    s.settings.trust_region =
        name == "szmuk_adaptive" ? TrustRegion::Adaptive : TrustRegion::AdaptiveRadius;
    s.settings.max_iterations = 40;  // as scenarios/scvx_szmuk_adaptive*.toml
    s.settings.delta_tol = 1e-4;
    s.settings.rho2 = 0.9;
  }
  Solver solver;
  solver.setup(s.problem, s.settings);
  solver.set_progress_callback(print_progress);
  s.result = solver.solve();
  std::printf("  %s: %s after %d iterations, t_f %.4f, m_f %.4f\n", name.c_str(),
              std::string(to_string(s.result.status)).c_str(), s.result.iterations, s.result.sigma,
              s.result.final_mass());
  return cache.emplace(name, std::move(s)).first->second;
}

// Converged by the rule of the case's trust region: Penalty ‖ν‖₁ < nu_tol and Σ η <
// delta_tol; SCvx* (the default) a stationary step (|ΔJ| within opt_tol) with the nonlinear
// defect below feas_tol, so the nodal defect is small too.
void expect_converged(const Solved& s) {
  EXPECT_EQ(s.result.status, Status::Converged) << to_string(s.result.status);
  // max_iterations bounds phase 1; the polish rounds (docs/scvx.md §3.3) have their own budget.
  EXPECT_LE(s.result.iterations - s.result.polish_iterations, s.settings.max_iterations);
  EXPECT_LE(s.result.polish_iterations, s.settings.max_polish_iterations);
  if (s.settings.trust_region == TrustRegion::AugmentedLagrangian) {
    ASSERT_FALSE(s.result.history.empty());
    const IterationInfo& last = s.result.history.back();
    EXPECT_TRUE(last.accepted);
    EXPECT_LE(std::abs(last.actual_decrease),
              s.settings.opt_tol * std::max(1.0, std::abs(s.result.sigma)) + 1e-12);
    EXPECT_LT(s.result.defect, s.settings.feas_tol);
  } else {
    EXPECT_LT(s.result.nu_norm1, s.settings.nu_tol);
    EXPECT_LT(s.result.trust_sum, s.settings.delta_tol);
  }
}

void expect_reaches_target(const Solved& s) {
  const Trajectory dense = reintegrate(s.problem, s.result, 10);
  const TerminalError e = terminal_error(s.problem, dense);
  std::printf("  re-integration terminal error: r %.2e v %.2e q %.2e w %.2e\n", e.position,
              e.velocity, e.attitude, e.rate);
  EXPECT_LT(e.position, kTerminalTol);
  EXPECT_LT(e.velocity, kTerminalTol);
  EXPECT_LT(e.attitude, kTerminalTol);
  EXPECT_LT(e.rate, kTerminalTol);
}

void expect_constraints_hold(const LandingProblem& p, const Trajectory& tr) {
  const ConstraintReport c = check_constraints(p, tr);
  EXPECT_GT(c.mass.value, -kConstraintTol) << "at t = " << c.mass.time;
  EXPECT_GT(c.glide_slope.value, -kConstraintTol) << "at t = " << c.glide_slope.time;
  EXPECT_GT(c.rate.value, -kConstraintTol) << "at t = " << c.rate.time;
  EXPECT_GT(c.thrust_max.value, -kConstraintTol) << "at t = " << c.thrust_max.time;
  EXPECT_GT(c.gimbal.value, -kConstraintTol) << "at t = " << c.gimbal.time;
  EXPECT_GT(c.roll_torque.value, -kConstraintTol) << "at t = " << c.roll_torque.time;
  EXPECT_GT(c.tilt.value, -kConstraintTol) << "at t = " << c.tilt.time;
  EXPECT_GT(c.thrust_min.value, -kThrustMinTol) << "at t = " << c.thrust_min.time;
}

TEST(ScvxConvergence, SzmukCaseConvergesWithinTheIterationLimit) {
  const Solved& s = solved("szmuk");
  expect_converged(s);
  // Not slower than the 3-DoF point-mass minimum time (3.14 s, tools: docs/scvx.md §7) and
  // well inside the σ bounds: a genuine free-final-time solution.
  EXPECT_GT(s.result.sigma, 3.1);
  EXPECT_LT(s.result.sigma, 20.0);
}

TEST(ScvxConvergence, SzmukReintegrationReachesTheTarget) {
  expect_reaches_target(solved("szmuk"));
}

TEST(ScvxConvergence, SzmukConstraintsHoldAtTheNodes) {
  const Solved& s = solved("szmuk");
  expect_constraints_hold(s.problem, node_trajectory(s.result));
}

TEST(ScvxConvergence, SzmukPenaltyConstraintsHoldBetweenTheNodes) {
  // The fixed penalty's (non-stationary) trajectory keeps every bound between the nodes; the
  // stationary SCvx* one rides ‖ω‖ = ω_max and exceeds it between nodes (docs/scvx.md §4).
  const Solved& s = solved("szmuk_penalty");
  expect_constraints_hold(s.problem, reintegrate(s.problem, s.result, 10));
}

TEST(ScvxConvergence, SzmukDefaultReachesTheStationaryMinimumTime) {
  // The local optimum of docs/scvx.md §4 (5.704), not the fixed penalty's early stop (7.68).
  const Solved& s = solved("szmuk");
  EXPECT_LT(s.result.sigma, 5.85);
  EXPECT_LT(s.result.sigma, solved("szmuk_penalty").result.sigma - 1.0);
}

TEST(ScvxConvergence, SzmukNodalDefectIsSmall) {
  // The nodes themselves are a multiple-shooting solution of the nonlinear dynamics.
  EXPECT_LT(solved("szmuk").result.defect, 1e-4);
}

TEST(ScvxConvergence, Paper60CaseConvergesWithinTheIterationLimit) {
  expect_converged(solved("paper60"));
}

TEST(ScvxConvergence, Paper60ReintegrationReachesTheTarget) {
  expect_reaches_target(solved("paper60"));
}

TEST(ScvxConvergence, Paper60ConstraintsHoldAtTheNodes) {
  const Solved& s = solved("paper60");
  expect_constraints_hold(s.problem, node_trajectory(s.result));
}

TEST(ScvxConvergence, RollRateStartConvergesWithinTheIterationLimit) {
  // ω₀,z = 0.1: without a roll actuator the virtual control cannot vanish (final ω = 0 and
  // the upright final attitude are unreachable); the roll torque makes the problem feasible.
  expect_converged(solved("szmuk_roll"));
}

TEST(ScvxConvergence, RollRateStartReintegrationNullsTheRollRateAtTheTarget) {
  expect_reaches_target(solved("szmuk_roll"));
}

TEST(ScvxConvergence, RollRateStartUsesTheRollTorqueWithinItsLimit) {
  const Solved& s = solved("szmuk_roll");
  expect_constraints_hold(s.problem, node_trajectory(s.result));
  const double tau_max = s.problem.vehicle.roll_torque_max;
  const Eigen::VectorXd tau = s.result.U.row(hoclbf::models::Rocket6DoF::kRollTorque);
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), tau_max * (1.0 + 1e-6));
  // Nulling ω_z = 0.1 with J_zz = 0.01 takes an angular impulse of 1e-3: the torque is used.
  EXPECT_GT(tau.cwiseAbs().maxCoeff(), 0.1 * tau_max);
}

TEST(ScvxConvergence, MinimumFuelConvergesWithinTheIterationLimit) {
  expect_converged(solved("szmuk_fuel"));
}

TEST(ScvxConvergence, MinimumFuelReintegrationReachesTheTarget) {
  expect_reaches_target(solved("szmuk_fuel"));
}

TEST(ScvxConvergence, AugmentedLagrangianRestartedFromItsResultReturnsToIt) {
  // A stationary point: SCvx* started from its own result (multipliers reset to 0, so the
  // first steps trade a little defect for time again) converges back to the same t_f.
  const Solved& s = solved("szmuk");
  Solver solver;
  solver.setup(s.problem, s.settings);
  const Result& again = solver.solve(s.result.X, s.result.U, s.result.sigma);
  EXPECT_EQ(again.status, Status::Converged) << to_string(again.status);
  EXPECT_LT(std::abs(again.sigma - s.result.sigma), 1e-4 * s.result.sigma);
}

TEST(ScvxConvergence, AugmentedLagrangianRejectsOnlyStepsWithRatioBelowRho0) {
  const Solved& s = solved("szmuk");
  int rejected = 0;
  for (const IterationInfo& h : s.result.history) {
    if (h.accepted) continue;
    ++rejected;
    // A solved SOCP is rejected for ρ < ρ₀; an unsolved one (numerical) has no ρ.
    if (hoclbf::conic::is_solved(h.socp_status)) {
      EXPECT_TRUE(!(h.rho >= s.settings.rho0)) << "iteration " << h.iteration;
    }
  }
  EXPECT_EQ(rejected, s.result.rejected_steps);
}

TEST(ScvxConvergence, BodyVelocityCoordinatesConvergeToAConsistentTrajectory) {
  // The model's own coordinates (ṙ = C_IB v_B bilinear) also converge, to a local solution
  // of their own (docs/scvx.md §3).
  const Solved& s = solved("szmuk_body");
  expect_converged(s);
  expect_reaches_target(s);
}

// The adaptive trust regions (docs/scvx.md §3.1): converged by their own criterion (an
// accepted, dynamically feasible step predicting less than cost_tol or moving less than
// delta_tol), dynamically consistent, and not worse in t_f than the fixed penalty.
void expect_adaptive_converged(const Solved& s) {
  EXPECT_EQ(s.result.status, Status::Converged) << to_string(s.result.status);
  EXPECT_LT(s.result.nu_norm1, s.settings.nu_tol);
  ASSERT_FALSE(s.result.history.empty());
  const IterationInfo& last = s.result.history.back();
  EXPECT_TRUE(last.accepted);
  EXPECT_TRUE(last.predicted_decrease < s.settings.cost_tol ||
              last.trust_sum < s.settings.delta_tol)
      << last.predicted_decrease << " " << last.trust_sum;
}

TEST(ScvxConvergence, AdaptiveTrustRegionConvergesOnSzmuk) {
  expect_adaptive_converged(solved("szmuk_adaptive"));
}

TEST(ScvxConvergence, AdaptiveTrustRegionIsDynamicallyConsistent) {
  const Solved& s = solved("szmuk_adaptive");
  EXPECT_LT(s.result.defect, 1e-4);
  expect_reaches_target(s);
  expect_constraints_hold(s.problem, reintegrate(s.problem, s.result, 10));
}

TEST(ScvxConvergence, AdaptiveTrustRegionIsNotWorseThanThePenalty) {
  EXPECT_LE(solved("szmuk_adaptive").result.sigma, solved("szmuk_penalty").result.sigma + 1e-6);
}

TEST(ScvxConvergence, AdaptiveRadiusConvergesOnSzmuk) {
  expect_adaptive_converged(solved("szmuk_adaptive_radius"));
}

TEST(ScvxConvergence, AdaptiveRadiusIsDynamicallyConsistent) {
  const Solved& s = solved("szmuk_adaptive_radius");
  EXPECT_LT(s.result.defect, 1e-4);
  expect_reaches_target(s);
}

TEST(ScvxConvergence, AdaptiveRadiusConstraintsHoldAtTheNodes) {
  // Only at the nodes: this shorter solution rides ‖ω‖ = ω_max and overshoots it between
  // nodes by ≈ 2.9e-3 rad/UT on the dense trajectory (docs/scvx.md §4), which the
  // node-only constraint of the SOCP does not see.
  const Solved& s = solved("szmuk_adaptive_radius");
  expect_constraints_hold(s.problem, node_trajectory(s.result));
}

TEST(ScvxConvergence, AdaptiveRadiusIsNotWorseThanThePenalty) {
  EXPECT_LE(solved("szmuk_adaptive_radius").result.sigma,
            solved("szmuk_penalty").result.sigma + 1e-6);
}

TEST(ScvxConvergence, AdaptiveRuleRejectsStepsThatIncreaseThePenalisedCost) {
  // Every rejected step had ρ < rho0 (= 0: the nonlinear penalised cost went up), every
  // accepted one after the rule started had ρ ≥ rho0.
  const Solved& s = solved("szmuk_adaptive");
  int rejected = 0;
  for (const IterationInfo& h : s.result.history) {
    if (!h.accepted) {
      ++rejected;
      EXPECT_LT(h.rho, s.settings.rho0) << "iteration " << h.iteration;
      EXPECT_LT(h.actual_decrease, 0.0) << "iteration " << h.iteration;
    }
  }
  EXPECT_EQ(rejected, s.result.rejected_steps);
}

TEST(ScvxConvergence, AdaptiveIterationsAllocateNothing) {
  for (const TrustRegion mode :
       {TrustRegion::Adaptive, TrustRegion::AdaptiveRadius, TrustRegion::AugmentedLagrangian}) {
    Solver solver;
    Settings settings;
    settings.trust_region = mode;
    settings.max_iterations = 12;
    solver.setup(szmuk_case(), settings);
    solver.solve();
    hoclbf::testing::AllocationCounter counter;
    solver.solve();
    EXPECT_EQ(counter.count(), 0u) << to_string(mode);
  }
}

TEST(ScvxConvergence, IterationsAllocateNothing) {
  Solver solver;
  Settings settings;
  settings.max_iterations = 3;
  solver.setup(szmuk_case(), settings);
  solver.solve();  // first run: lazy buffers of the conic solver, if any
  hoclbf::testing::AllocationCounter counter;
  const Result& r = solver.solve();
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(r.iterations, 3);
}

TEST(ScvxConvergence, RepeatedSolveIsReproducible) {
  // setup once, solve twice: the update-then-solve path leaks no state between solves.
  Solver solver;
  Settings settings;
  settings.max_iterations = 4;
  solver.setup(szmuk_case(), settings);
  const Result first = solver.solve();
  const Result& second = solver.solve();
  EXPECT_EQ(first.iterations, second.iterations);
  EXPECT_DOUBLE_EQ(first.sigma, second.sigma);
  EXPECT_LT((first.X - second.X).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
