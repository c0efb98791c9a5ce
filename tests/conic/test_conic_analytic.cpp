// Problems with hand-derived solutions (derivations in the comments: KKT conditions).
#include <gtest/gtest.h>

#include <cmath>

#include "conic_test_util.hpp"

namespace hoclbf::conic {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::make_problem;

const Result& solve(Solver& s, const Problem& p, Settings st = {}) {
  s.setup(p, st);
  return s.solve();
}

// min −x1 − x2  s.t. x1 + 2x2 ≤ 4, 3x1 + x2 ≤ 6, x ≥ 0.
// Both rows active: x = (8/5, 6/5); duals from (1, 1) = y1 (1, 2) + y2 (3, 1): y = (2/5, 1/5).
TEST(ConicAnalytic, LinearProgramHitsVertexWithExactDuals) {
  MatrixXd A(4, 2);
  A << 1, 2, 3, 1, -1, 0, 0, -1;
  const Problem p =
      make_problem(MatrixXd::Zero(2, 2), VectorXd::Constant(2, -1.0), A,
                   (VectorXd(4) << 4, 6, 0, 0).finished(), {{ConeType::Nonnegative, 4}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 1.6, 1e-7);
  EXPECT_NEAR(r.x[1], 1.2, 1e-7);
  EXPECT_NEAR(r.z[0], 0.4, 1e-7);
  EXPECT_NEAR(r.z[1], 0.2, 1e-7);
  EXPECT_NEAR(r.objective, -2.8, 1e-7);
}

// min ½‖x‖² − x1 − x2  s.t. x ≤ 0.5: unconstrained optimum (1, 1) is cut to (0.5, 0.5);
// stationarity x − 1 + z = 0 gives z = 0.5, objective 0.25 − 1 = −0.75.
TEST(ConicAnalytic, BoxConstrainedQuadraticProgram) {
  const Problem p =
      make_problem(MatrixXd::Identity(2, 2), VectorXd::Constant(2, -1.0), MatrixXd::Identity(2, 2),
                   VectorXd::Constant(2, 0.5), {{ConeType::Nonnegative, 2}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 0.5, 1e-7);
  EXPECT_NEAR(r.x[1], 0.5, 1e-7);
  EXPECT_NEAR(r.z[0], 0.5, 1e-7);
  EXPECT_NEAR(r.objective, -0.75, 1e-7);
}

// min x1 + x2  s.t. ‖(x1, x2)‖ ≤ 1, i.e. s = (1, x1, x2) ∈ SOC.
// x = −(1, 1)/√2, objective −√2; dual z = (√2, 1, 1) from q + Aᵀz = 0 and complementarity.
TEST(ConicAnalytic, SecondOrderConeProgramOnUnitDisc) {
  MatrixXd A(3, 2);
  A << 0, 0, -1, 0, 0, -1;
  const Problem p = make_problem(MatrixXd::Zero(2, 2), VectorXd::Ones(2), A,
                                 (VectorXd(3) << 1, 0, 0).finished(), {{ConeType::SecondOrder, 3}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], -1.0 / std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(r.x[1], -1.0 / std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(r.z[0], std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(r.z[1], 1.0, 1e-6);
  EXPECT_NEAR(r.objective, -std::sqrt(2.0), 1e-7);
}

// min ½‖x‖²  s.t. x1 + x2 + x3 = 3, x1 ≤ 0.5.
// KKT: x2 = x3 = −z_e, x1 = −z_e − z_i; x1 = 0.5 active → x2 = x3 = 1.25, z_e = −1.25,
// z_i = 0.75; objective ½(0.25 + 2·1.5625) = 1.6875.
TEST(ConicAnalytic, EqualityAndInequalityConstrainedQuadraticProgram) {
  MatrixXd A(2, 3);
  A << 1, 1, 1, 1, 0, 0;
  const Problem p = make_problem(MatrixXd::Identity(3, 3), VectorXd::Zero(3), A,
                                 (VectorXd(2) << 3, 0.5).finished(),
                                 {{ConeType::Zero, 1}, {ConeType::Nonnegative, 1}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 0.5, 1e-7);
  EXPECT_NEAR(r.x[1], 1.25, 1e-7);
  EXPECT_NEAR(r.x[2], 1.25, 1e-7);
  EXPECT_NEAR(r.z[0], -1.25, 1e-7);
  EXPECT_NEAR(r.z[1], 0.75, 1e-7);
  EXPECT_NEAR(r.objective, 1.6875, 1e-7);
}

// Pure equality QP: min ½‖x‖² s.t. x1 + x2 + x3 = 3 → x = (1, 1, 1), z = −1.
TEST(ConicAnalytic, EqualityOnlyQuadraticProgram) {
  const Problem p = make_problem(MatrixXd::Identity(3, 3), VectorXd::Zero(3), MatrixXd::Ones(1, 3),
                                 VectorXd::Constant(1, 3.0), {{ConeType::Zero, 1}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.x[i], 1.0, 1e-8);
  EXPECT_NEAR(r.z[0], -1.0, 1e-8);
}

// The same equality written twice (redundant, rank-deficient rows): x unchanged, and the
// multipliers of the two copies add up to the single-row multiplier −1.
TEST(ConicAnalytic, RedundantEqualityRowsKeepTheSolution) {
  const Problem p = make_problem(MatrixXd::Identity(3, 3), VectorXd::Zero(3), MatrixXd::Ones(2, 3),
                                 VectorXd::Constant(2, 3.0), {{ConeType::Zero, 2}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.x[i], 1.0, 1e-7);
  EXPECT_NEAR(r.z[0] + r.z[1], -1.0, 1e-7);
}

// Rank-deficient A (second row = 2 × first): min ½‖x‖² s.t. x1 + x2 ≥ 1, 2x1 + 2x2 ≥ 2.
// Minimum-norm point of the half-plane: x = (0.5, 0.5), objective 0.25.
TEST(ConicAnalytic, RankDeficientInequalityRows) {
  MatrixXd A(2, 2);
  A << -1, -1, -2, -2;
  const Problem p = make_problem(MatrixXd::Identity(2, 2), VectorXd::Zero(2), A,
                                 (VectorXd(2) << -1, -2).finished(), {{ConeType::Nonnegative, 2}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 0.5, 1e-7);
  EXPECT_NEAR(r.x[1], 0.5, 1e-7);
  EXPECT_NEAR(r.objective, 0.25, 1e-7);
}

// A variable that appears in no constraint and not in P but has q = 0 (a zero column in the
// KKT matrix apart from regularisation): the rest of the solution must be unaffected.
// min x1 s.t. x1 ≥ 2 (x2 free, q2 = 0) → x1 = 2, objective 2.
TEST(ConicAnalytic, ZeroColumnVariableDoesNotBreakTheSolve) {
  MatrixXd A(1, 2);
  A << -1, 0;
  const Problem p = make_problem(MatrixXd::Zero(2, 2), (VectorXd(2) << 1, 0).finished(), A,
                                 VectorXd::Constant(1, -2.0), {{ConeType::Nonnegative, 1}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 2.0, 1e-7);
  EXPECT_NEAR(r.objective, 2.0, 1e-7);
}

// Tight cone: ‖(x1, x2)‖ ≤ x3 with x3 = 0 leaves the single point 0 (no Slater point).
// min x1 + x2 + x3 → x = 0, objective 0; reduced accuracy is acceptable here.
TEST(ConicAnalytic, TightConeWithSingleFeasiblePoint) {
  MatrixXd A(4, 3);
  A << 0, 0, 1, 0, 0, -1, -1, 0, 0, 0, -1, 0;
  const Problem p = make_problem(MatrixXd::Zero(3, 3), VectorXd::Ones(3), A, VectorXd::Zero(4),
                                 {{ConeType::Zero, 1}, {ConeType::SecondOrder, 3}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_TRUE(is_solved(r.status)) << to_string(r.status);
  EXPECT_NEAR(r.x.norm(), 0.0, 1e-4);
  EXPECT_NEAR(r.objective, 0.0, 1e-4);
}

// SOC active at the optimum together with a quadratic cost: min ½‖x − (3, 0)‖² s.t. ‖x‖ ≤ 1.
// Projection onto the unit disc: x = (1, 0), objective ½·4 = 2.
TEST(ConicAnalytic, QuadraticObjectiveProjectsOntoSecondOrderCone) {
  MatrixXd A(3, 2);
  A << 0, 0, -1, 0, 0, -1;
  const Problem p = make_problem(MatrixXd::Identity(2, 2), (VectorXd(2) << -3, 0).finished(), A,
                                 (VectorXd(3) << 1, 0, 0).finished(), {{ConeType::SecondOrder, 3}});
  Solver s;
  const Result& r = solve(s, p);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 1.0, 1e-7);
  EXPECT_NEAR(r.x[1], 0.0, 1e-7);
  EXPECT_NEAR(r.objective + 4.5, 2.0, 1e-7);  // ½xᵀx − 3x1 = −2.5 = 2 − 4.5
}

// Without equilibration, regularisation or refinement the same LP still solves (the
// algorithm does not depend on them for an easy problem); guards the settings switches.
TEST(ConicAnalytic, LinearProgramWithoutEquilibrationOrRefinement) {
  MatrixXd A(4, 2);
  A << 1, 2, 3, 1, -1, 0, 0, -1;
  const Problem p =
      make_problem(MatrixXd::Zero(2, 2), VectorXd::Constant(2, -1.0), A,
                   (VectorXd(4) << 4, 6, 0, 0).finished(), {{ConeType::Nonnegative, 4}});
  Settings st;
  st.equilibrate = false;
  st.iterative_refinement = false;
  Solver s;
  const Result& r = solve(s, p, st);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], 1.6, 1e-6);
  EXPECT_NEAR(r.x[1], 1.2, 1e-6);
}

}  // namespace
}  // namespace hoclbf::conic
