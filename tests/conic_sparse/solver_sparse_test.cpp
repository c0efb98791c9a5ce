// The conic solver end to end with Backend::Sparse: against the dense backend on mid sizes,
// against the optimality conditions themselves on large ones, and the real-time rules.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "allocation_counter.hpp"
#include "hoclbf/conic/solver.hpp"
#include "random_conic_problems.hpp"
#include "scvx_sized_problem.hpp"

namespace {

using namespace hoclbf::conic;
namespace gen = hoclbf::conic::testing;

Settings sparse_settings() {
  Settings s;
  s.backend = Backend::Sparse;
  return s;
}

double objective_of(const Problem& p, const Eigen::VectorXd& x) {
  const Eigen::VectorXd Px = p.P.selfadjointView<Eigen::Upper>() * x;
  return 0.5 * x.dot(Px) + p.q.dot(x);
}

// Distance of v from cone c (0 inside); for K* = K (all cones here are self-dual).
double cone_violation(const Cone& c, const double* v) {
  if (c.type == ConeType::Zero) return 0.0;  // s on equality rows is checked as s = 0 below
  if (c.type == ConeType::Nonnegative) {
    double worst = 0.0;
    for (int i = 0; i < c.dim; ++i) worst = std::max(worst, -v[i]);
    return worst;
  }
  double nu = 0.0;
  for (int i = 1; i < c.dim; ++i) nu += v[i] * v[i];
  return std::max(0.0, std::sqrt(nu) - v[0]);
}

// The KKT conditions of the conic program, checked from the returned (x, s, z) alone:
// Ax + s = b, Px + q + Aᵀz = 0, s ∈ K, z ∈ K*, sᵀz = 0 — all relative to the data scale.
void expect_optimal(const Problem& p, const Result& r, double tol) {
  ASSERT_TRUE(is_solved(r.status)) << to_string(r.status);
  const Eigen::VectorXd primal = p.A * r.x + r.s - p.b;
  const Eigen::VectorXd dual = Eigen::VectorXd(p.P.selfadjointView<Eigen::Upper>() * r.x) + p.q +
                               Eigen::VectorXd(p.A.transpose() * r.z);
  const double scale_p =
      1.0 + std::max(p.b.lpNorm<Eigen::Infinity>(), (p.A * r.x).lpNorm<Eigen::Infinity>());
  const double scale_d = 1.0 + p.q.lpNorm<Eigen::Infinity>();
  EXPECT_LT(primal.lpNorm<Eigen::Infinity>() / scale_p, tol);
  EXPECT_LT(dual.lpNorm<Eigen::Infinity>() / scale_d, tol);
  int row = 0;
  for (const Cone& c : p.cones) {
    EXPECT_LT(cone_violation(c, r.s.data() + row), tol) << "s, cone at row " << row;
    EXPECT_LT(cone_violation(c, r.z.data() + row), tol) << "z, cone at row " << row;
    if (c.type == ConeType::Zero) {
      EXPECT_LT(r.s.segment(row, c.dim).lpNorm<Eigen::Infinity>(), tol);
    }
    row += c.dim;
  }
  const double obj = objective_of(p, r.x);
  EXPECT_LT(std::abs(r.s.dot(r.z)) / (1.0 + std::abs(obj)), 10 * tol);
  EXPECT_NEAR(r.objective, obj, 1e-6 * (1.0 + std::abs(obj)));
}

void expect_sparse_matches_dense(const Problem& prob) {
  Solver sparse, dense;
  sparse.setup(prob, sparse_settings());
  Settings ds;
  ds.backend = Backend::Dense;
  dense.setup(prob, ds);
  const Result rs = sparse.solve();
  const Result rd = dense.solve();
  ASSERT_EQ(rs.status, Status::Solved);
  ASSERT_EQ(rd.status, Status::Solved);
  EXPECT_EQ(rs.backend_used, Backend::Sparse);
  EXPECT_EQ(rd.backend_used, Backend::Dense);
  EXPECT_NEAR(rs.objective, rd.objective, 1e-7 * std::abs(rd.objective));
}

TEST(ConicSparse, MatchesDenseBackendObjectiveAt200Variables) {
  expect_sparse_matches_dense(gen::random_sparse_qp_socp(
      {.n = 200, .zero_rows = 10, .nonneg_rows = 150, .soc_count = 20, .seed = 1}));
}

TEST(ConicSparse, MatchesDenseBackendObjectiveAt400Variables) {
  expect_sparse_matches_dense(gen::random_sparse_qp_socp(
      {.n = 400, .zero_rows = 20, .nonneg_rows = 300, .soc_count = 40, .seed = 2}));
}

TEST(ConicSparse, MatchesDenseBackendObjectiveOnPureSocp) {
  // P = 0.1·I only (p_factor_rows = 1 barely adds to it) and many cones.
  expect_sparse_matches_dense(gen::random_sparse_qp_socp({.n = 300,
                                                          .zero_rows = 5,
                                                          .nonneg_rows = 20,
                                                          .soc_count = 80,
                                                          .p_factor_rows = 1,
                                                          .seed = 3}));
}

TEST(ConicSparse, MatchesDenseBackendObjectiveOnSmallStaircase) {
  expect_sparse_matches_dense(gen::staircase_socp({.nodes = 6, .seed = 4}));
}

TEST(ConicSparse, SolvesThreeThousandVariableBandedProblemToOptimality) {
  // Banded (as in discretised trajectories): a random pattern of this size fills L densely.
  const Problem prob = gen::random_sparse_qp_socp({.n = 3000,
                                                   .zero_rows = 100,
                                                   .nonneg_rows = 2000,
                                                   .soc_count = 200,
                                                   .bandwidth = 30,
                                                   .seed = 5});
  Solver solver;
  solver.setup(prob, sparse_settings());
  expect_optimal(prob, solver.solve(), 1e-6);
}

TEST(ConicSparse, SolvesScvxSizedStaircaseToOptimality) {
  const Problem prob = gen::staircase_socp({.nodes = 50, .seed = 6});
  ASSERT_EQ(prob.A.cols(), 2301);
  Solver solver;
  solver.setup(prob, sparse_settings());
  expect_optimal(prob, solver.solve(), 1e-6);
}

// Equilibrated P of 1e-6 and zero on most variables (tools/gen/scvx_sized_problem.hpp): with
// the x block regularised by ε = 1e-8 regardless of P, the constant solve stalled in the last
// iterations and the solve ended almost_solved after 69 iterations (kkt_sparse.cpp).
TEST(ConicSparse, SolvesScvxSizedSocpWithSmallHessianToFullAccuracy) {
  const Problem prob = hoclbf::gen::scvx_sized_problem();
  Solver solver;
  solver.setup(prob, sparse_settings());
  const Result& r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << to_string(r.status) << " after " << r.iterations;
  EXPECT_LT(r.iterations, 40);
  expect_optimal(prob, r, 1e-6);
}

TEST(ConicSparse, RedundantEqualityRowLeavesObjectiveUnchanged) {
  // A repeated equality row makes K₀ singular (rank-deficient A_eq); the regularised factor
  // plus refinement must still reach the optimum of the problem without the repeat.
  const Problem base = gen::random_sparse_qp_socp(
      {.n = 300, .zero_rows = 10, .nonneg_rows = 200, .soc_count = 20, .seed = 11});
  const int m = static_cast<int>(base.A.rows()), n = static_cast<int>(base.A.cols());
  const int eq = base.cones[0].dim;
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < n; ++j) {
    for (SparseMatrix::InnerIterator it(base.A, j); it; ++it) {
      const int r = static_cast<int>(it.row());
      t.emplace_back(r < eq ? r : r + 1, j, it.value());
      if (r == 0) t.emplace_back(eq, j, it.value());  // copy of row 0 as the last equality
    }
  }
  Problem repeated = base;
  repeated.A.resize(m + 1, n);
  repeated.A.setFromTriplets(t.begin(), t.end());
  repeated.A.makeCompressed();
  repeated.b.resize(m + 1);
  repeated.b << base.b.head(eq), base.b[0], base.b.tail(m - eq);
  repeated.cones[0].dim = eq + 1;

  Solver a, b;
  a.setup(base, sparse_settings());
  b.setup(repeated, sparse_settings());
  const Result ra = a.solve();
  const Result rb = b.solve();
  ASSERT_EQ(ra.status, Status::Solved);
  ASSERT_EQ(rb.status, Status::Solved);
  EXPECT_NEAR(rb.objective, ra.objective, 1e-7 * std::abs(ra.objective));
}

TEST(ConicSparse, UpdatedSolveMatchesFreshSetup) {
  // The update-then-solve path must carry nothing over from the previous solve.
  // Second problem: same patterns, new values, made feasible again by construction.
  const Problem first = gen::random_sparse_qp_socp({.n = 300, .seed = 7});
  Problem second = first;
  std::mt19937 g(8);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (int p = 0; p < second.A.nonZeros(); ++p) second.A.valuePtr()[p] *= u(g);
  const double p_scale = u(g);  // one common factor keeps P positive semidefinite
  for (int p = 0; p < second.P.nonZeros(); ++p) second.P.valuePtr()[p] *= p_scale;
  gen::detail_gen::finish_feasible(second, g);

  Solver updated;
  updated.setup(first, sparse_settings());
  ASSERT_EQ(updated.solve().status, Status::Solved);
  ASSERT_TRUE(updated.update_P({second.P.valuePtr(), std::size_t(second.P.nonZeros())}));
  ASSERT_TRUE(updated.update_A({second.A.valuePtr(), std::size_t(second.A.nonZeros())}));
  ASSERT_TRUE(updated.update_q({second.q.data(), std::size_t(second.q.size())}));
  ASSERT_TRUE(updated.update_b({second.b.data(), std::size_t(second.b.size())}));
  const Result ru = updated.solve();

  Solver fresh;
  fresh.setup(second, sparse_settings());
  const Result rf = fresh.solve();
  ASSERT_EQ(rf.status, Status::Solved) << to_string(rf.status);
  ASSERT_EQ(ru.status, Status::Solved) << to_string(ru.status);
  EXPECT_NEAR(ru.objective, rf.objective, 1e-7 * std::abs(rf.objective));
  EXPECT_LT((ru.x - rf.x).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + rf.x.lpNorm<Eigen::Infinity>()));
}

TEST(ConicSparse, ManyConsecutiveUpdatedSolvesMatchFreshSolves) {
  // State leaking between solves shows up only over long update-then-solve runs
  // (docs/reference-values.md); each updated solve must equal a fresh setup on the same data.
  Problem prob = gen::staircase_socp({.nodes = 4, .seed = 12});
  Solver updated;
  updated.setup(prob, sparse_settings());
  std::mt19937 g(13);
  for (int run = 0; run < 100; ++run) {
    gen::detail_gen::finish_feasible(prob, g);  // new q and b, same P and A
    ASSERT_TRUE(updated.update_q({prob.q.data(), std::size_t(prob.q.size())}));
    ASSERT_TRUE(updated.update_b({prob.b.data(), std::size_t(prob.b.size())}));
    const Result ru = updated.solve();
    Solver fresh;
    fresh.setup(prob, sparse_settings());
    const Result rf = fresh.solve();
    ASSERT_EQ(rf.status, Status::Solved) << "run " << run;
    ASSERT_EQ(ru.status, Status::Solved) << "run " << run;
    ASSERT_NEAR(ru.objective, rf.objective, 1e-7 * (1.0 + std::abs(rf.objective))) << "run " << run;
  }
}

TEST(ConicSparse, UpdateAndSolveAllocateNothing) {
  const Problem prob = gen::staircase_socp({.nodes = 10, .seed = 9});
  Solver solver;
  solver.setup(prob, sparse_settings());
  ASSERT_TRUE(is_solved(solver.solve().status));
  Eigen::VectorXd q = prob.q * 1.1;
  Eigen::VectorXd b = prob.b;
  b.array() += 0.01;
  hoclbf::testing::AllocationCounter counter;
  const bool ok_q = solver.update_q({q.data(), std::size_t(q.size())});
  const bool ok_b = solver.update_b({b.data(), std::size_t(b.size())});
  const Status st = solver.solve().status;
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(ok_q && ok_b);
  EXPECT_TRUE(is_solved(st)) << to_string(st);
}

TEST(ConicSparse, AutomaticPicksSparseAboveDenseMaxSize) {
  const Problem prob = gen::random_sparse_qp_socp({.n = 200, .seed = 10});
  Settings s;
  s.backend = Backend::Automatic;
  s.dense_max_size = 100;
  Solver solver;
  solver.setup(prob, s);
  EXPECT_EQ(solver.solve().backend_used, Backend::Sparse);
}

}  // namespace

namespace {

TEST(ConicSparse, AutomaticTolerancesResolveToZeroOnTheSparseBackend) {
  // docs/conic.md §Design choices: the early Ruiz stop and the inexact refinement floor are
  // dense-backend defaults only.
  Solver solver;
  solver.setup(gen::random_sparse_qp_socp({.n = 200, .seed = 10}), sparse_settings());
  EXPECT_EQ(solver.settings().equilibrate_tolerance, 0.0);
  EXPECT_EQ(solver.settings().iterative_refinement_mu_fraction, 0.0);
}

}  // namespace
