// SCvx ends with a clear status on cases it cannot solve, and bad input is rejected at setup
// with the field named (docs/scvx.md §6).
#include <gtest/gtest.h>

#include <numbers>
#include <stdexcept>
#include <string>

#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;

std::string setup_error(const LandingProblem& p, const Settings& s) {
  try {
    Solver solver;
    solver.setup(p, s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ScvxFailure, IterationLimitOneEndsWithMaxIterations) {
  Settings s;
  s.max_iterations = 1;
  Solver solver;
  solver.setup(szmuk_case(), s);
  const Result& r = solver.solve();
  EXPECT_EQ(r.status, Status::MaxIterations);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(r.history.size(), 1u);
  // One step from the straight-line guess cannot be dynamically consistent yet.
  EXPECT_GT(r.defect, 1e-3);
}

TEST(ScvxFailure, ThrustTooWeakToHoverEndsWithMaxIterationsAndVirtualControl) {
  // T_max = 0.6 cannot hold up m ≥ 1 in g = 1: every SOCP stays feasible through ν, but ν
  // never vanishes, so the iteration limit ends the run (no hang, a clear status).
  LandingProblem p = szmuk_case();
  p.vehicle.T_max = 0.6;
  Settings s;
  s.max_iterations = 6;
  Solver solver;
  solver.setup(p, s);
  const Result& r = solver.solve();
  EXPECT_EQ(r.status, Status::MaxIterations) << to_string(r.status);
  EXPECT_EQ(r.iterations, 6);
  EXPECT_GT(r.nu_norm1, s.nu_tol);
}

TEST(ScvxFailure, InitialStateOutsideTheRateLimitEndsWithSocpFailed) {
  // x(0) is imposed exactly and violates ‖ω‖ ≤ ω_max: no SOCP point exists (ν only enters
  // the dynamics), so the conic solver returns an infeasibility certificate.
  LandingProblem p = szmuk_case();
  p.x_initial.segment<3>(hoclbf::models::Rocket6DoF::kRate) =
      Eigen::Vector3d(2.0 * p.vehicle.omega_max, 0.0, 0.0);
  Solver solver;
  solver.setup(p, Settings{});
  const Result& r = solver.solve();
  EXPECT_EQ(r.status, Status::SocpFailed);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_TRUE(hoclbf::conic::is_infeasible(r.last_socp_status))
      << hoclbf::conic::to_string(r.last_socp_status);
}

TEST(ScvxFailure, TooFewNodesIsRejectedNamingTheField) {
  Settings s;
  s.K = 2;
  EXPECT_NE(setup_error(szmuk_case(), s).find("Settings.K = 2"), std::string::npos);
}

TEST(ScvxFailure, InitialMassAtDryMassIsRejectedNamingTheField) {
  LandingProblem p = szmuk_case();
  p.x_initial(0) = p.vehicle.m_dry;
  EXPECT_NE(setup_error(p, Settings{}).find("x_initial(0)"), std::string::npos);
}

TEST(ScvxFailure, NonUnitInitialAttitudeIsRejectedNamingTheField) {
  LandingProblem p = szmuk_case();
  p.x_initial(7) = 2.0;
  EXPECT_NE(setup_error(p, Settings{}).find("x_initial(7..10)"), std::string::npos);
}

TEST(ScvxFailure, FreeFinalAttitudeWithImposedVelocityIsRejectedInInertialCoordinates) {
  LandingProblem p = szmuk_case();
  for (int i = 7; i < 11; ++i) p.final_fixed[static_cast<std::size_t>(i)] = false;
  EXPECT_NE(setup_error(p, Settings{}).find("final_fixed (attitude)"), std::string::npos);
}

TEST(ScvxFailure, NegativeTrustWeightIsRejectedNamingTheField) {
  Settings s;
  s.w_trust = -1.0;
  EXPECT_NE(setup_error(szmuk_case(), s).find("Settings.w_trust = -1"), std::string::npos);
}

TEST(ScvxFailure, GuessOfTheWrongSizeEndsWithAStatus) {
  Solver solver;
  solver.setup(szmuk_case(), Settings{});
  const Result& r = solver.solve(Eigen::MatrixXd::Zero(14, 3), Eigen::MatrixXd::Zero(3, 3), 3.0);
  EXPECT_EQ(r.status, Status::DiscretisationFailed);
  EXPECT_EQ(r.iterations, 0);
}

}  // namespace
