// setup() validation: bad problems throw InvalidProblem whose message names field and index.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "conic_test_util.hpp"

namespace hoclbf::conic {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

Problem small_problem() {
  MatrixXd A(2, 2);
  A << 1, 0, 0, 1;
  return test::make_problem(MatrixXd::Identity(2, 2), VectorXd::Ones(2), A, VectorXd::Ones(2),
                            {{ConeType::Nonnegative, 2}});
}

std::string setup_error(const Problem& p, const Settings& st = {}) {
  Solver s;
  try {
    s.setup(p, st);
  } catch (const InvalidProblem& e) {
    return e.what();
  }
  return "";
}

void expect_mentions(const std::string& msg, std::initializer_list<const char*> parts) {
  ASSERT_FALSE(msg.empty()) << "setup did not throw";
  for (const char* part : parts) EXPECT_NE(msg.find(part), std::string::npos) << msg;
}

TEST(ConicSetup, ValidProblemSetsUp) {
  Solver s;
  EXPECT_NO_THROW(s.setup(small_problem()));
  EXPECT_TRUE(s.is_setup());
}

TEST(ConicSetup, NaNInQIsNamedWithIndex) {
  Problem p = small_problem();
  p.q[1] = std::nan("");
  expect_mentions(setup_error(p), {"Problem.q[1]", "nan"});
}

TEST(ConicSetup, InfInBIsNamedWithIndex) {
  Problem p = small_problem();
  p.b[0] = std::numeric_limits<double>::infinity();
  expect_mentions(setup_error(p), {"Problem.b[0]", "inf"});
}

TEST(ConicSetup, NaNInAIsNamedWithRowAndColumn) {
  Problem p = small_problem();
  p.A.coeffRef(1, 1) = std::nan("");
  expect_mentions(setup_error(p), {"Problem.A(1, 1)"});
}

TEST(ConicSetup, LowerTriangleEntryInPIsRejected) {
  Problem p = small_problem();
  p.P.insert(1, 0) = 0.5;
  expect_mentions(setup_error(p), {"Problem.P(1, 0)", "below the diagonal"});
}

TEST(ConicSetup, ColumnCountOfAMustMatchQ) {
  Problem p = small_problem();
  p.q = VectorXd::Ones(3);
  p.P.resize(3, 3);
  expect_mentions(setup_error(p), {"Problem.A", "2 columns", "3 entries"});
}

TEST(ConicSetup, PMustBeSquareOfSizeN) {
  Problem p = small_problem();
  p.P.resize(3, 3);
  expect_mentions(setup_error(p), {"Problem.P", "3x3"});
}

TEST(ConicSetup, LengthOfBMustMatchRowsOfA) {
  Problem p = small_problem();
  p.b = VectorXd::Ones(3);
  expect_mentions(setup_error(p), {"Problem.b", "3 entries", "2 rows"});
}

TEST(ConicSetup, ConeDimensionsMustAddUpToRows) {
  Problem p = small_problem();
  p.cones = {{ConeType::Nonnegative, 1}};
  expect_mentions(setup_error(p), {"Problem.cones", "add up to 1", "2 rows"});
}

TEST(ConicSetup, ConeOfSizeZeroIsRejectedWithIndex) {
  Problem p = small_problem();
  p.cones = {{ConeType::Nonnegative, 2}, {ConeType::SecondOrder, 0}};
  expect_mentions(setup_error(p), {"Problem.cones[1].dim", "0"});
}

TEST(ConicSetup, NegativeToleranceIsRejected) {
  Settings st;
  st.tol_feas = -1.0;
  expect_mentions(setup_error(small_problem(), st), {"Settings.tol_feas"});
}

TEST(ConicSetup, EquilibrationToleranceOfOneIsRejected) {
  Settings st;
  st.equilibrate_tolerance = 1.0;
  expect_mentions(setup_error(small_problem(), st), {"Settings.equilibrate_tolerance", "1"});
}

TEST(ConicSetup, RefinementMuFractionOfOneIsRejected) {
  Settings st;
  st.iterative_refinement_mu_fraction = 1.0;
  expect_mentions(setup_error(small_problem(), st), {"Settings.iterative_refinement_mu_fraction"});
}

TEST(ConicSetup, AutomaticTolerancesResolveForTheDenseBackend) {
  Solver s;
  s.setup(small_problem());
  EXPECT_EQ(s.settings().equilibrate_tolerance, 0.1);
  EXPECT_EQ(s.settings().iterative_refinement_mu_fraction, 1e-2);
}

TEST(ConicSetup, ExplicitTolerancesAreKept) {
  Settings st;
  st.equilibrate_tolerance = 0.0;
  st.iterative_refinement_mu_fraction = 0.0;
  Solver s;
  s.setup(small_problem(), st);
  EXPECT_EQ(s.settings().equilibrate_tolerance, 0.0);
  EXPECT_EQ(s.settings().iterative_refinement_mu_fraction, 0.0);
}

// An explicit Backend::Sparse overrides Automatic's dense choice even at 4 rows + columns, and
// solves min ½‖x‖² + 1ᵀx s.t. x ≤ 1 to its closed form x = (−1, −1), objective −1.
TEST(ConicSetup, ExplicitSparseBackendIsUsedBelowDenseMaxSize) {
  Settings st;
  st.backend = Backend::Sparse;
  Solver s;
  s.setup(small_problem(), st);
  const Result& r = s.solve();
  EXPECT_EQ(r.backend_used, Backend::Sparse);
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.x[0], -1.0, 1e-8);
  EXPECT_NEAR(r.x[1], -1.0, 1e-8);
  EXPECT_NEAR(r.objective, -1.0, 1e-8);
}

TEST(ConicSetup, SolveBeforeSetupIsInvalidData) {
  Solver s;
  EXPECT_EQ(s.solve().status, Status::InvalidData);
}

TEST(ConicSetup, AutomaticBackendPicksDenseAtSmallSize) {
  Solver s;
  s.setup(small_problem());
  EXPECT_EQ(s.solve().backend_used, Backend::Dense);
}

}  // namespace
}  // namespace hoclbf::conic
