// Infeasible and unbounded problems end in certificates, checked against the problem data:
// primal infeasible: Aᵀz ≈ 0, bᵀz = −1 < 0, z ∈ K*; dual infeasible: Px ≈ 0, Ax ∈ −K, qᵀx = −1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <utility>

#include "conic_test_util.hpp"

namespace hoclbf::conic {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::make_problem;

// A random PSD P = GᵀG and q with standard normal entries (G drawn first, row by row).
std::pair<MatrixXd, VectorXd> random_objective(int n, std::mt19937& gen) {
  std::normal_distribution<double> N01;
  MatrixXd G(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) G(i, j) = N01(gen);
  VectorXd q(n);
  for (int i = 0; i < n; ++i) q[i] = N01(gen);
  return {G.transpose() * G, q};
}

void expect_primal_certificate(const Problem& p, const Result& r) {
  ASSERT_EQ(r.status, Status::PrimalInfeasible) << to_string(r.status);
  const MatrixXd A = MatrixXd(p.A);
  EXPECT_NEAR(p.b.dot(r.z), -1.0, 1e-9);
  EXPECT_LT((A.transpose() * r.z).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LT(test::cone_violation(p, r.z, true), 1e-9);
}

void expect_dual_certificate(const Problem& p, const Result& r) {
  ASSERT_EQ(r.status, Status::DualInfeasible) << to_string(r.status);
  const MatrixXd A = MatrixXd(p.A);
  EXPECT_NEAR(p.q.dot(r.x), -1.0, 1e-9);
  EXPECT_LT((test::full_P(p) * r.x).lpNorm<Eigen::Infinity>(), 1e-6);
  // Ax ∈ −K  ⇔  −Ax ∈ K.
  const VectorXd neg_Ax = -(A * r.x);
  EXPECT_LT(test::cone_violation(p, neg_Ax, false), 1e-6);
}

// x ≥ 1 and x ≤ 0: z = (1, 1)/1 gives Aᵀz = 0, bᵀz = −1.
TEST(ConicCertificates, ContradictoryBoundsArePrimalInfeasible) {
  MatrixXd A(2, 1);
  A << -1, 1;
  const Problem p = make_problem(MatrixXd::Zero(1, 1), VectorXd::Ones(1), A,
                                 (VectorXd(2) << -1, 0).finished(), {{ConeType::Nonnegative, 2}});
  Solver s;
  s.setup(p);
  expect_primal_certificate(p, s.solve());
}

// ‖x‖ ≤ 1 (SOC) together with x1 ≥ 2.
TEST(ConicCertificates, DiscAndHalfPlaneApartArePrimalInfeasible) {
  MatrixXd A(4, 2);
  A << -1, 0, 0, 0, -1, 0, 0, -1;
  const Problem p = make_problem(MatrixXd::Identity(2, 2), VectorXd::Zero(2), A,
                                 (VectorXd(4) << -2, 1, 0, 0).finished(),
                                 {{ConeType::Nonnegative, 1}, {ConeType::SecondOrder, 3}});
  Solver s;
  s.setup(p);
  expect_primal_certificate(p, s.solve());
}

// Inconsistent equalities end (almost) primal infeasible with z on the equality rows only:
// bᵀz = −1, ‖Aᵀz‖∞ within the reduced tolerance (the IPM's −ε on those rows leaves Aᵀz̃ of the
// size of Px + q against bᵀz̃ ≈ −‖Ax − b‖²/ε; solver.cpp, equality_certificate).
void expect_equality_certificate(const Problem& p, const Result& r, int m_eq) {
  ASSERT_TRUE(is_infeasible(r.status)) << to_string(r.status) << ": " << r.message;
  const MatrixXd A = MatrixXd(p.A);
  EXPECT_NEAR(p.b.dot(r.z), -1.0, 1e-9);
  EXPECT_LT((A.transpose() * r.z).lpNorm<Eigen::Infinity>(), 5e-5);
  EXPECT_EQ(r.z.tail(r.z.size() - m_eq).lpNorm<Eigen::Infinity>(), 0.0);
}

// x₁ + x₂ = 1 and x₁ + x₂ = 2 (with x ≥ 0): the certificate is z = (1, −1, 0, 0).
TEST(ConicCertificates, InconsistentEqualitiesArePrimalInfeasibleWithCertificateOnTheirRows) {
  MatrixXd A(4, 2);
  A << 1, 1, 1, 1, -1, 0, 0, -1;
  const Problem p = make_problem(MatrixXd::Identity(2, 2), VectorXd::Ones(2), A,
                                 (VectorXd(4) << 1, 2, 0, 0).finished(),
                                 {{ConeType::Zero, 2}, {ConeType::Nonnegative, 2}});
  for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
    Settings st;
    st.backend = backend;
    Solver s;
    s.setup(p, st);
    const Result& r = s.solve();
    SCOPED_TRACE(backend == Backend::Dense ? "dense" : "sparse");
    expect_equality_certificate(p, r, 2);
    EXPECT_NEAR(r.z[0], 1.0, 1e-6);
    EXPECT_NEAR(r.z[1], -1.0, 1e-6);
  }
}

// Random family: three equality rows of which the third is the sum of the first two with its
// right-hand side off by one, a box, a random PSD objective; both backends.
TEST(ConicCertificates, RandomInconsistentEqualityFamilyIsPrimalInfeasible) {
  std::mt19937 gen(12);
  std::normal_distribution<double> N01;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 4 + trial % 5, m_eq = 3;
    MatrixXd A = MatrixXd::Zero(m_eq + 2 * n, n);
    VectorXd b = VectorXd::Zero(A.rows());
    for (int j = 0; j < n; ++j) {
      A(0, j) = N01(gen);
      A(1, j) = N01(gen);
      A(2, j) = A(0, j) + A(1, j);
      A(m_eq + 2 * j, j) = 1;  // box −3 ≤ x ≤ 3
      A(m_eq + 2 * j + 1, j) = -1;
      b[m_eq + 2 * j] = b[m_eq + 2 * j + 1] = 3;
    }
    b[0] = N01(gen);
    b[1] = N01(gen);
    b[2] = b[0] + b[1] + 1.0;
    const auto [P, q] = random_objective(n, gen);
    const Problem p =
        make_problem(P, q, A, b, {{ConeType::Zero, m_eq}, {ConeType::Nonnegative, 2 * n}});
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      Settings st;
      st.backend = backend;
      Solver s;
      s.setup(p, st);
      SCOPED_TRACE("trial " + std::to_string(trial) +
                   (backend == Backend::Dense ? " dense" : " sparse"));
      expect_equality_certificate(p, s.solve(), m_eq);
    }
  }
}

// Random family: a box, a consistent equality aᵀx = β, the contradictory pair aᵀx ≤ β − 1,
// −aᵀx ≤ −β, and a random PSD objective.
TEST(ConicCertificates, RandomInconsistentFamilyIsPrimalInfeasible) {
  std::mt19937 gen(11);
  std::normal_distribution<double> N01;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 4 + trial % 5, m_box = 2 * n;
    MatrixXd A = MatrixXd::Zero(m_box + 2, n);
    VectorXd b = VectorXd::Zero(A.rows());
    for (int i = 0; i < n; ++i) {  // box −3 ≤ x ≤ 3
      A(2 * i, i) = 1;
      A(2 * i + 1, i) = -1;
      b[2 * i] = b[2 * i + 1] = 3;
    }
    VectorXd a(n);
    for (int i = 0; i < n; ++i) a[i] = N01(gen);
    const double beta = N01(gen);
    A.row(m_box) = a.transpose();
    b[m_box] = beta - 1.0;
    A.row(m_box + 1) = -a.transpose();
    b[m_box + 1] = -beta;
    MatrixXd Afull(m_box + 3, n);
    Afull << a.transpose(), A.topRows(m_box + 2);
    VectorXd bfull(m_box + 3);
    bfull << beta, b.head(m_box + 2);
    const auto [P, q] = random_objective(n, gen);
    const Problem p =
        make_problem(P, q, Afull, bfull, {{ConeType::Zero, 1}, {ConeType::Nonnegative, m_box + 2}});
    Solver s;
    Settings st;
    st.verbose = trial == 0 && std::getenv("CONIC_VERBOSE") ? 1 : 0;
    s.setup(p, st);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_primal_certificate(p, s.solve());
  }
}

// min −x s.t. x ≥ 0: x = 1 is a ray with qᵀx = −1.
TEST(ConicCertificates, UnboundedLinearProgramIsDualInfeasible) {
  const Problem p = make_problem(MatrixXd::Zero(1, 1), -VectorXd::Ones(1), -MatrixXd::Ones(1, 1),
                                 VectorXd::Zero(1), {{ConeType::Nonnegative, 1}});
  Solver s;
  s.setup(p);
  expect_dual_certificate(p, s.solve());
}

// Random family: P = GᵀG with a null direction d (Gd = 0), constraints with A d ≤ 0 (rows
// of the form cᵀx ≤ β with cᵀd ≤ 0), q with qᵀd < 0 → unbounded along d.
TEST(ConicCertificates, RandomUnboundedFamilyIsDualInfeasible) {
  std::mt19937 gen(5);
  std::normal_distribution<double> N01;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 5, m = 2 * n;
    VectorXd d(n);
    for (int i = 0; i < n; ++i) d[i] = N01(gen);
    d.normalize();
    const MatrixXd Proj = MatrixXd::Identity(n, n) - d * d.transpose();
    MatrixXd G(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) G(i, j) = N01(gen);
    G = G * Proj;  // G d = 0
    MatrixXd A(m, n);
    VectorXd b(m);
    for (int i = 0; i < m; ++i) {
      VectorXd c(n);
      for (int j = 0; j < n; ++j) c[j] = N01(gen);
      if (c.dot(d) > 0) c -= 2.0 * c.dot(d) * d;  // reflect so cᵀd ≤ 0
      A.row(i) = c.transpose();
      b[i] = std::abs(N01(gen)) + 0.1;  // x = 0 strictly feasible
    }
    VectorXd q(n);
    for (int j = 0; j < n; ++j) q[j] = N01(gen);
    q -= (q.dot(d) + 1.0) * d;  // qᵀd = −1
    const Problem p = make_problem(G.transpose() * G, q, A, b, {{ConeType::Nonnegative, m}});
    Solver s;
    s.setup(p);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_dual_certificate(p, s.solve());
  }
}

// Unbounded SOCP: min −t s.t. ‖u‖ ≤ t (t, u free otherwise) — t → ∞ along (1, 0).
TEST(ConicCertificates, UnboundedSecondOrderConeProgramIsDualInfeasible) {
  const Problem p =
      make_problem(MatrixXd::Zero(3, 3), (VectorXd(3) << -1, 0, 0).finished(),
                   -MatrixXd::Identity(3, 3), VectorXd::Zero(3), {{ConeType::SecondOrder, 3}});
  Solver s;
  s.setup(p);
  expect_dual_certificate(p, s.solve());
}

}  // namespace
}  // namespace hoclbf::conic
