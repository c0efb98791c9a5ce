// The continuous-time check of SCvx* (check_path, docs/scvx.md §3.3) against trajectories
// whose between-node extrema are known in closed form: the ‖ω‖ peak of a thrust that swings
// across the body axis, and the ‖T‖ dip of a first-order-hold thrust that turns.
#include <gtest/gtest.h>

#include <cmath>

#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;
using hoclbf::models::Rocket6DoF;

// K = 3 nodes over σ = 2 (Δt = 1 per interval). The lateral thrust T_y swings from +a to −a
// on interval 0 and back on interval 1: the torque r_T × T = (l T_y, 0, 0) (r_T = (0, 0, −l))
// keeps ω on the body x axis, where ω × Jω = 0, so ω_x(s) = (l a Δt / J_x)(s − s²) on
// interval 0 (and its negative on interval 1): ‖ω‖ peaks at mid-interval at l a Δt/(4 J_x)
// and is 0 at every node.
struct Swing {
  LandingProblem problem = szmuk_case();
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(kNu, 3);
  double sigma = 2.0;
  double peak = 0.0;
  Swing() {
    const double a = 0.5, b = 2.0;
    U.col(0) << 0.0, a, b, 0.0;
    U.col(1) << 0.0, -a, b, 0.0;
    U.col(2) << 0.0, a, b, 0.0;
    const double l = -problem.vehicle.r_T(2);
    peak = l * a * 1.0 / (4.0 * problem.vehicle.J(0, 0));
    problem.vehicle.omega_max = peak / 2.0;
  }
};

TEST(ScvxPathCheck, RatePeakBetweenNodesMatchesTheClosedForm) {
  const Swing s;
  const PathCheck c = check_path(s.problem, s.U, s.sigma, 16);
  ASSERT_TRUE(c.finite);
  EXPECT_NEAR(c.rate, s.peak - s.problem.vehicle.omega_max, 1e-9);
}

TEST(ScvxPathCheck, RefinementFindsThePeakBetweenSubSamples) {
  // Three sub-samples per interval (s = 0, 1/3, 2/3, 1) straddle the peak at s = 1/2, where
  // they see only 8/9 of it; the golden-section refinement finds the peak itself.
  const Swing s;
  const PathCheck c = check_path(s.problem, s.U, s.sigma, 3);
  EXPECT_NEAR(c.rate, s.peak - s.problem.vehicle.omega_max, 1e-9);
  EXPECT_GT(c.rate - (8.0 / 9.0 * s.peak - s.problem.vehicle.omega_max), 1e-3);
}

TEST(ScvxPathCheck, NodesAloneMissTheRatePeak) {
  // The same trajectory sampled at its nodes only (what the SOCP constrains) holds the bound.
  const Swing s;
  Result r;
  r.U = s.U;
  r.sigma = s.sigma;
  r.X = Eigen::MatrixXd::Zero(kNx, 3);
  const Trajectory dense = reintegrate(s.problem, r, 1);
  EXPECT_GE(check_constraints(s.problem, dense).rate.value, -1e-12);
  EXPECT_GT(check_path(s.problem, s.U, s.sigma).rate, 0.01);
}

TEST(ScvxPathCheck, RateWithinTheBoundReportsNoViolation) {
  Swing s;
  s.problem.vehicle.omega_max = 1.01 * s.peak;
  EXPECT_EQ(check_path(s.problem, s.U, s.sigma).rate, 0.0);
}

TEST(ScvxPathCheck, ThrustDipOfATurningSegmentIsExact) {
  // T from (c, 0, e) to (−c, 0, e): ‖T‖ ≥ ‖T_node‖ at the nodes, e at mid-interval.
  LandingProblem p = szmuk_case();
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(kNu, 3);
  const double c = 0.4, e = 0.25;
  U.col(0) << c, 0.0, e, 0.0;
  U.col(1) << -c, 0.0, e, 0.0;
  U.col(2) << -c, 0.0, e, 0.0;
  const PathCheck pc = check_path(p, U, 1.0);
  EXPECT_NEAR(pc.thrust_min, p.vehicle.T_min - e, 1e-12);
  EXPECT_GT(std::hypot(c, e), p.vehicle.T_min);  // the nodes hold it
}

TEST(ScvxPathCheck, TerminalMissIsTheReintegrationsMiss) {
  // The check integrates as reintegrate() does: the same final state.
  const Swing s;
  Result r;
  r.U = s.U;
  r.sigma = s.sigma;
  r.X = Eigen::MatrixXd::Zero(kNx, 3);
  const TerminalError e = terminal_error(s.problem, reintegrate(s.problem, r, 7));
  const PathCheck c = check_path(s.problem, s.U, s.sigma);
  EXPECT_NEAR(c.terminal.position, e.position, 1e-8);
  EXPECT_NEAR(c.terminal.velocity, e.velocity, 1e-8);
}

}  // namespace
