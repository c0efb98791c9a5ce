// The per-step HOCLBF program (tools/gen/control_step_problem): every random feasible instance
// solves to 1e-8, the update path equals a fresh setup, and the update path allocates nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "conic_test_util.hpp"
#include "control_step_problem.hpp"

namespace hoclbf::conic {
namespace {

constexpr int kInstances = 10000;

double objective_at(const Problem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(test::full_P(p) * x) + p.q.dot(x);
}

std::span<const double> values(const SparseMatrix& M) {
  return {M.valuePtr(), static_cast<std::size_t>(M.nonZeros())};
}
std::span<const double> values(const Eigen::VectorXd& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

// Independent check of each solution: primal/dual residuals, cone membership and
// complementarity from the data, and optimality against the known feasible point.
TEST(ConicControlStep, EveryRandomFeasibleInstanceSolvesToTolerance) {
  int solved = 0;
  for (int seed = 0; seed < kInstances; ++seed) {
    const auto inst = gen::control_step_problem(seed);
    Solver s;
    s.setup(inst.problem);
    const Result& r = s.solve();
    if (r.status != Status::Solved) {
      ADD_FAILURE() << "seed " << seed << ": " << to_string(r.status) << " " << r.message;
      continue;
    }
    ++solved;
    const auto e = test::kkt_errors(inst.problem, r);
    EXPECT_LT(e.primal, 1e-6) << "seed " << seed;
    EXPECT_LT(e.dual, 1e-6) << "seed " << seed;
    EXPECT_LT(e.s_cone, 1e-9) << "seed " << seed;
    EXPECT_LT(e.z_cone, 1e-9) << "seed " << seed;
    // Termination is on |pcost − dcost| relative to max(1, |objective|) (docs/conic.md);
    // sᵀz = gap − xᵀr_d + r_pᵀz also carries the residual terms, hence the looser bound.
    const double scale = std::max(1.0, std::abs(r.objective));
    EXPECT_LT(e.complementarity, 1e-6 * scale) << "seed " << seed;
    EXPECT_LT(e.gap, 1e-7 * scale) << "seed " << seed;
    EXPECT_LE(r.objective, objective_at(inst.problem, inst.feasible_point) + 1e-7)
        << "seed " << seed;
  }
  EXPECT_EQ(solved, kInstances);
}

// 10,000 consecutive update_* + solve cycles on one solver: each Solved, each equal (1e-9) to
// a fresh setup + solve of the same data, and not a single heap allocation in the cycles.
TEST(ConicControlStep, UpdatePathMatchesFreshSetupAndAllocatesNothing) {
  Solver hot;
  hot.setup(gen::control_step_problem(123456789).problem);
  hot.solve();
  std::size_t news = 0;
  double worst = 0.0;
  for (int seed = 0; seed < kInstances; ++seed) {
    const auto inst = gen::control_step_problem(seed);
    const Problem& p = inst.problem;
    testing::AllocationCounter counter;
    hot.update_P(values(p.P));
    hot.update_q(values(p.q));
    hot.update_A(values(p.A));
    hot.update_b(values(p.b));
    const Result& r = hot.solve();
    news += counter.count();
    ASSERT_EQ(r.status, Status::Solved) << "seed " << seed;

    Solver fresh;
    fresh.setup(p);
    const Result& f = fresh.solve();
    ASSERT_EQ(f.status, Status::Solved) << "seed " << seed;
    worst = std::max(worst, (r.x - f.x).lpNorm<Eigen::Infinity>());
    worst = std::max(worst, (r.z - f.z).lpNorm<Eigen::Infinity>());
  }
  EXPECT_LE(worst, 1e-9);
  EXPECT_EQ(news, 0u);
}

TEST(ConicControlStep, NonFiniteUpdateGivesInvalidDataWithoutThrowing) {
  const auto inst = gen::control_step_problem(7);
  Solver s;
  s.setup(inst.problem);
  Eigen::VectorXd q = inst.problem.q;
  q[3] = std::nan("");
  EXPECT_FALSE(s.update_q(values(q)));
  const Result* r = nullptr;
  EXPECT_NO_THROW(r = &s.solve());
  EXPECT_EQ(r->status, Status::InvalidData);
  EXPECT_NE(r->message.find("update_q"), std::string_view::npos);
  // A finite update of the same field clears the flag.
  EXPECT_TRUE(s.update_q(values(inst.problem.q)));
  EXPECT_EQ(s.solve().status, Status::Solved);
}

TEST(ConicControlStep, InfiniteMatrixValueGivesInvalidData) {
  const auto inst = gen::control_step_problem(8);
  Solver s;
  s.setup(inst.problem);
  std::vector<double> a(values(inst.problem.A).begin(), values(inst.problem.A).end());
  a[5] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(s.update_A(a));
  EXPECT_EQ(s.solve().status, Status::InvalidData);
}

TEST(ConicControlStep, WrongLengthUpdateIsRejected) {
  const auto inst = gen::control_step_problem(9);
  Solver s;
  s.setup(inst.problem);
  const std::vector<double> b(inst.problem.b.size() - 1, 0.0);
  EXPECT_FALSE(s.update_b(b));
  EXPECT_EQ(s.solve().status, Status::InvalidData);
}

}  // namespace
}  // namespace hoclbf::conic
