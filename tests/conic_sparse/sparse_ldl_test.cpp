// SparseLdl against Eigen's dense LU on random quasi-definite KKT-shaped matrices.
#include "sparse_ldl.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "allocation_counter.hpp"

namespace {

using hoclbf::conic::detail::DynamicRegularization;
using hoclbf::conic::detail::LdlOrdering;
using hoclbf::conic::detail::SparseLdl;
using SparseMatrix = SparseLdl::SparseMatrix;

struct QuasiDefinite {
  SparseMatrix upper;  // upper triangle of [P+εI, Aᵀ; A, −(H+δI)]
  std::vector<int> signs;
};

// P = BBᵀ + εI with sparse B (positive definite), A sparse m×n, H positive diagonal.
QuasiDefinite random_quasi_definite(int n, int m, double density, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> pos(0.1, 2.0);
  std::bernoulli_distribution keep(density);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (keep(gen)) B(i, j) = u(gen);
    }
  }
  Eigen::MatrixXd P = B * B.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i <= j; ++i) {
      if (P(i, j) != 0.0) t.emplace_back(i, j, P(i, j));
    }
  }
  for (int r = 0; r < m; ++r) {
    bool any = false;
    for (int j = 0; j < n; ++j) {
      if (keep(gen)) {
        t.emplace_back(j, n + r, u(gen));  // Aᵀ block: row j (variable), column n + r
        any = true;
      }
    }
    if (!any) t.emplace_back(r % n, n + r, 1.0);
    t.emplace_back(n + r, n + r, -pos(gen));
  }
  QuasiDefinite qd;
  qd.upper.resize(n + m, n + m);
  qd.upper.setFromTriplets(t.begin(), t.end());
  qd.upper.makeCompressed();
  qd.signs.assign(n + m, 1);
  for (int r = 0; r < m; ++r) qd.signs[n + r] = -1;
  return qd;
}

Eigen::MatrixXd dense_symmetric(const SparseMatrix& upper) {
  Eigen::MatrixXd U = Eigen::MatrixXd(upper);
  Eigen::MatrixXd K = U + U.transpose();
  K.diagonal() = U.diagonal();
  return K;
}

Eigen::VectorXd random_vector(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(gen);
  return v;
}

double relative_error(const Eigen::VectorXd& x, const Eigen::VectorXd& ref) {
  return (x - ref).norm() / ref.norm();
}

std::vector<double> values_of(const SparseMatrix& m) {
  return std::vector<double>(m.valuePtr(), m.valuePtr() + m.nonZeros());
}

void expect_solves_like_dense_lu(int n, int m, double density, unsigned seed, LdlOrdering ord) {
  const QuasiDefinite qd = random_quasi_definite(n, m, density, seed);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs, ord);
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  ASSERT_TRUE(ldl.factor(DynamicRegularization{}));
  EXPECT_EQ(ldl.regularized_pivots(), 0);
  const Eigen::VectorXd b = random_vector(n + m, seed + 1);
  const Eigen::VectorXd ref = dense_symmetric(qd.upper).partialPivLu().solve(b);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  EXPECT_LT(relative_error(x, ref), 1e-10) << "n=" << n << " m=" << m << " seed=" << seed;
}

TEST(SparseLdl, SolvesRandomQuasiDefiniteLikeDenseLuWithAmd) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    expect_solves_like_dense_lu(10 + 7 * seed, 5 + 4 * seed, 0.08, seed, LdlOrdering::Amd);
  }
}

TEST(SparseLdl, SolvesRandomQuasiDefiniteLikeDenseLuWithNaturalOrder) {
  for (unsigned seed = 1; seed <= 10; ++seed) {
    expect_solves_like_dense_lu(10 + 7 * seed, 5 + 4 * seed, 0.08, 100 + seed,
                                LdlOrdering::Natural);
  }
}

TEST(SparseLdl, SolvesLargerSparseSystemLikeDenseLu) {
  expect_solves_like_dense_lu(400, 300, 0.005, 7, LdlOrdering::Amd);
}

TEST(SparseLdl, PivotSignsMatchQuasiDefiniteInertia) {
  // A quasi-definite matrix has, in every symmetric order, n positive and m negative
  // pivots (Vanderbei 1995): pivot k belongs to original index perm()[k].
  const QuasiDefinite qd = random_quasi_definite(40, 25, 0.1, 3);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  ASSERT_TRUE(ldl.factor(DynamicRegularization{.enabled = false}));
  for (int k = 0; k < ldl.size(); ++k) {
    EXPECT_EQ(ldl.pivots()[k] > 0.0, qd.signs[ldl.perm()[k]] > 0) << "pivot " << k;
  }
}

TEST(SparseLdl, AmdOrdersArrowMatrixWithoutFill) {
  // Arrow matrix with a dense first row/column: eliminating the hub first fills L
  // completely, eliminating it last gives no fill (n − 1 off-diagonal entries).
  const int n = 30;
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < n; ++j) {
    t.emplace_back(j, j, j == 0 ? double(n) : 1.0);
    if (j > 0) t.emplace_back(0, j, 0.1);
  }
  SparseMatrix upper(n, n);
  upper.setFromTriplets(t.begin(), t.end());
  upper.makeCompressed();
  const std::vector<int> signs(n, 1);
  SparseLdl natural, amd;
  natural.analyze(upper, signs, LdlOrdering::Natural);
  amd.analyze(upper, signs, LdlOrdering::Amd);
  EXPECT_EQ(natural.nonzeros_L(), n * (n - 1) / 2);
  EXPECT_EQ(amd.nonzeros_L(), n - 1);
}

TEST(SparseLdl, NumericFactorAndSolveAllocateNothing) {
  const QuasiDefinite qd = random_quasi_definite(200, 150, 0.02, 11);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  const std::vector<double> values = values_of(qd.upper);
  Eigen::VectorXd x = random_vector(350, 12);
  hoclbf::testing::AllocationCounter counter;
  const bool set = ldl.set_values(values);
  const bool ok = ldl.factor(DynamicRegularization{});
  ldl.solve(x);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(set);
  EXPECT_TRUE(ok);
}

TEST(SparseLdl, RefactorWithNewValuesGivesNewSolution) {
  // Same pattern, new numbers: nothing from the first factorisation may leak.
  QuasiDefinite qd = random_quasi_definite(60, 40, 0.08, 21);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  ASSERT_TRUE(ldl.factor(DynamicRegularization{}));
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  const int n = 60;
  for (int j = 0; j < qd.upper.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(qd.upper, j); it; ++it) {
      // Quasi-definiteness survives new A entries and positive scaling of the −H diagonal.
      const bool a_block = it.row() < n && it.col() >= n;
      const bool h_diagonal = it.row() == it.col() && it.col() >= n;
      if (a_block) it.valueRef() *= -scale(gen);
      if (h_diagonal) it.valueRef() *= scale(gen);
    }
  }
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  ASSERT_TRUE(ldl.factor(DynamicRegularization{}));
  const Eigen::VectorXd b = random_vector(100, 22);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  const Eigen::VectorXd ref = dense_symmetric(qd.upper).partialPivLu().solve(b);
  EXPECT_LT(relative_error(x, ref), 1e-10);
}

TEST(SparseLdl, SetValueWritesOneSlotThroughTheMap) {
  QuasiDefinite qd = random_quasi_definite(30, 20, 0.1, 31);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  // Change the last diagonal entry (slot nnz−1: last column's last row is its diagonal).
  const int last = static_cast<int>(qd.upper.nonZeros()) - 1;
  qd.upper.valuePtr()[last] = -7.5;
  ldl.set_value(last, -7.5);
  ASSERT_TRUE(ldl.factor(DynamicRegularization{}));
  const Eigen::VectorXd b = random_vector(50, 32);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  EXPECT_LT(relative_error(x, dense_symmetric(qd.upper).partialPivLu().solve(b)), 1e-10);
}

TEST(SparseLdl, SchurComplementPivotOfWrongSignIsReplacedByMinusDelta) {
  // K = [1 1; 1 1] in natural order: d₁ = 1 (+, fine), d₂ = 1 − 1·1·1 = 0 but expected −,
  // so it becomes −δ and the factor is that of [1 1; 1 1−δ].
  SparseMatrix upper(2, 2);
  std::vector<Eigen::Triplet<double>> t{{0, 0, 1.0}, {0, 1, 1.0}, {1, 1, 1.0}};
  upper.setFromTriplets(t.begin(), t.end());
  upper.makeCompressed();
  const std::vector<int> signs{1, -1};
  SparseLdl ldl;
  ldl.analyze(upper, signs, LdlOrdering::Natural);
  ASSERT_TRUE(ldl.set_values(values_of(upper)));
  const double delta = 1e-3;
  ASSERT_TRUE(ldl.factor(DynamicRegularization{.enabled = true, .eps = 1e-13, .delta = delta}));
  EXPECT_EQ(ldl.regularized_pivots(), 1);
  EXPECT_DOUBLE_EQ(ldl.pivots()[1], -delta);
  Eigen::Matrix2d regularized;
  regularized << 1.0, 1.0, 1.0, 1.0 - delta;
  const Eigen::Vector2d b(0.3, -0.7);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  EXPECT_LT(relative_error(x, regularized.partialPivLu().solve(b)), 1e-10);
}

TEST(SparseLdl, WrongSignPivotIsReplacedRelativeToTheTermsThatCancelled) {
  // K = [1 c; c b], c = 1e6, b = 1e12 − 1e9, both pivots expected +: d₂ = b − c² = −1e9 is the
  // difference of terms of size 1e12, so it becomes relative_delta·(|b| + c²), not δ.
  const double c = 1e6, b = 1e12 - 1e9;
  SparseMatrix upper(2, 2);
  std::vector<Eigen::Triplet<double>> t{{0, 0, 1.0}, {0, 1, c}, {1, 1, b}};
  upper.setFromTriplets(t.begin(), t.end());
  upper.makeCompressed();
  const std::vector<int> signs{1, 1};
  SparseLdl ldl;
  ldl.analyze(upper, signs, LdlOrdering::Natural);
  ASSERT_TRUE(ldl.set_values(values_of(upper)));
  const DynamicRegularization reg{
      .enabled = true, .eps = 1e-13, .delta = 2e-7, .relative_delta = 1e-11};
  ASSERT_TRUE(ldl.factor(reg));
  EXPECT_EQ(ldl.regularized_pivots(), 1);
  EXPECT_NEAR(ldl.pivots()[1], 1e-11 * (b + c * c), 1e-6);
}

TEST(SparseLdl, GivenOrderIsUsedAndSolvesLikeDenseLu) {
  const QuasiDefinite qd = random_quasi_definite(12, 8, 0.3, 21);
  std::vector<int> order(20);
  for (int k = 0; k < 20; ++k) order[k] = (7 * k + 3) % 20;  // a permutation (gcd(7,20)=1)
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs, std::span<const int>(order));
  EXPECT_TRUE(std::equal(order.begin(), order.end(), ldl.perm().begin()));
  ASSERT_TRUE(ldl.set_values(values_of(qd.upper)));
  ASSERT_TRUE(ldl.factor(DynamicRegularization{}));
  const Eigen::VectorXd b = random_vector(20, 22);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  EXPECT_LT(relative_error(x, dense_symmetric(qd.upper).partialPivLu().solve(b)), 1e-10);
}

TEST(SparseLdl, AnalyzeRejectsOrderThatIsNotAPermutation) {
  const QuasiDefinite qd = random_quasi_definite(3, 2, 0.5, 23);
  const std::vector<int> order{0, 1, 2, 2, 4};
  SparseLdl ldl;
  try {
    ldl.analyze(qd.upper, qd.signs, std::span<const int>(order));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("order[3] = 2"), std::string::npos) << e.what();
  }
}

TEST(SparseLdl, TinyAndWrongSignDiagonalPivotsAreRegularizedWithAmd) {
  // Decoupled indices keep their diagonal as the pivot in any order: a tiny positive
  // entry where + is expected and a positive entry where − is expected are replaced.
  QuasiDefinite qd = random_quasi_definite(20, 10, 0.15, 41);
  const int n = 20, m = 10, N = n + m;
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < N; ++j) {
    for (SparseMatrix::InnerIterator it(qd.upper, j); it; ++it) {
      t.emplace_back(it.row(), it.col(), it.value());
    }
  }
  // Two extra decoupled indices: N (expected +, value 1e-15) and N+1 (expected −, value 0.5).
  t.emplace_back(N, N, 1e-15);
  t.emplace_back(N + 1, N + 1, 0.5);
  SparseMatrix upper(N + 2, N + 2);
  upper.setFromTriplets(t.begin(), t.end());
  upper.makeCompressed();
  std::vector<int> signs = qd.signs;
  signs.push_back(1);
  signs.push_back(-1);
  SparseLdl ldl;
  ldl.analyze(upper, signs);
  ASSERT_TRUE(ldl.set_values(values_of(upper)));
  const double delta = 1e-4;
  ASSERT_TRUE(ldl.factor(DynamicRegularization{.enabled = true, .eps = 1e-12, .delta = delta}));
  EXPECT_EQ(ldl.regularized_pivots(), 2);
  Eigen::MatrixXd K = dense_symmetric(upper);
  K(N, N) = delta;
  K(N + 1, N + 1) = -delta;
  const Eigen::VectorXd b = random_vector(N + 2, 42);
  Eigen::VectorXd x = b;
  ldl.solve(x);
  EXPECT_LT(relative_error(x, K.partialPivLu().solve(b)), 1e-10);
}

TEST(SparseLdl, ZeroPivotFailsWithoutDynamicRegularization) {
  SparseMatrix upper(2, 2);
  std::vector<Eigen::Triplet<double>> t{{0, 0, 1.0}, {0, 1, 1.0}, {1, 1, 1.0}};
  upper.setFromTriplets(t.begin(), t.end());
  upper.makeCompressed();
  SparseLdl ldl;
  ldl.analyze(upper, std::vector<int>{1, -1}, LdlOrdering::Natural);
  ASSERT_TRUE(ldl.set_values(values_of(upper)));
  EXPECT_FALSE(ldl.factor(DynamicRegularization{.enabled = false}));
  EXPECT_FALSE(ldl.is_factored());
}

TEST(SparseLdl, NonFiniteValueFailsFactor) {
  QuasiDefinite qd = random_quasi_definite(10, 5, 0.3, 51);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  std::vector<double> values = values_of(qd.upper);
  values[0] = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(ldl.set_values(values));
  EXPECT_FALSE(ldl.factor(DynamicRegularization{}));
}

TEST(SparseLdl, SetValuesRejectsWrongLength) {
  QuasiDefinite qd = random_quasi_definite(10, 5, 0.3, 61);
  SparseLdl ldl;
  ldl.analyze(qd.upper, qd.signs);
  std::vector<double> values = values_of(qd.upper);
  values.pop_back();
  EXPECT_FALSE(ldl.set_values(values));
}

TEST(SparseLdl, AnalyzeRejectsEntryBelowDiagonal) {
  SparseMatrix full(2, 2);
  std::vector<Eigen::Triplet<double>> t{{0, 0, 1.0}, {1, 0, 1.0}, {1, 1, -1.0}};
  full.setFromTriplets(t.begin(), t.end());
  full.makeCompressed();
  SparseLdl ldl;
  try {
    ldl.analyze(full, std::vector<int>{1, -1});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("entry (1, 0)"), std::string::npos) << e.what();
  }
}

TEST(SparseLdl, AnalyzeRejectsSignOtherThanPlusMinusOne) {
  const QuasiDefinite qd = random_quasi_definite(4, 2, 0.5, 71);
  std::vector<int> signs = qd.signs;
  signs[3] = 0;
  SparseLdl ldl;
  try {
    ldl.analyze(qd.upper, signs);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("signs[3] = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
