// Generated families of infeasible, unbounded and degenerate problems (docs/conic.md
// §Certificates, §Problem checks), each checked by construction: every certificate is verified
// against the problem data, not against solver internals.
//
//   dual infeasible:   Px ≈ 0, −Ax ∈ K, qᵀx = −1
//   primal infeasible: Aᵀz ≈ 0, z ∈ K*, bᵀz = −1
//
// CVXOPT is no reference here: its conelp/coneqp refuse problems with rank([P; A; G]) < n (every
// line family below) and, on dependent inconsistent equalities (x₁ + x₂ = 1, x₁ + x₂ = 2,
// x ≥ 0), conelp reports "optimal".
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "allocation_counter.hpp"
#include "conic_test_util.hpp"

namespace hoclbf::conic {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::make_problem;

constexpr int kTrials = 300;  // problems per family (each solved on both backends)

struct Gen {
  std::mt19937 rng;
  explicit Gen(unsigned seed) : rng(seed) {}
  double normal() { return std::normal_distribution<double>()(rng); }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
  MatrixXd matrix(int r, int c) {
    MatrixXd M(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) M(i, j) = normal();
    return M;
  }
  VectorXd vector(int k) { return matrix(k, 1).col(0); }
  // Cones over m rows: m_eq zero-cone rows, then orthant and second-order blocks.
  std::vector<Cone> cones(int m, int m_eq) {
    std::vector<Cone> K;
    if (m_eq > 0) K.push_back({ConeType::Zero, m_eq});
    int left = m - m_eq;
    while (left > 0) {
      const int d = std::min(left, integer(1, 5));
      K.push_back({integer(0, 1) == 0 ? ConeType::Nonnegative : ConeType::SecondOrder, d});
      left -= d;
    }
    return K;
  }
  // A point of K's interior (0 on zero-cone rows); dual = true: of K*'s (free on zero rows).
  VectorXd interior(const std::vector<Cone>& K, bool dual) {
    int m = 0;
    for (const Cone& c : K) m += c.dim;
    VectorXd v(m);
    int off = 0;
    for (const Cone& c : K) {
      if (c.type == ConeType::Zero) {
        for (int i = 0; i < c.dim; ++i) v[off + i] = dual ? normal() : 0.0;
      } else if (c.type == ConeType::Nonnegative) {
        for (int i = 0; i < c.dim; ++i) v[off + i] = uniform(0.1, 2.0);
      } else {
        double nu = 0.0;
        for (int i = 1; i < c.dim; ++i) {
          v[off + i] = normal();
          nu += v[off + i] * v[off + i];
        }
        v[off] = std::sqrt(nu) + uniform(0.1, 2.0);
      }
      off += c.dim;
    }
    return v;
  }
};

std::string tag(int trial, Backend backend) {
  return "trial " + std::to_string(trial) + (backend == Backend::Dense ? " dense" : " sparse");
}

const Result& solve(Solver& solver, const Problem& p, Backend backend) {
  Settings st;
  st.backend = backend;
  solver.setup(p, st);
  return solver.solve();
}

void expect_dual_certificate(const Problem& p, const Result& r) {
  ASSERT_EQ(r.status, Status::DualInfeasible) << to_string(r.status) << ": " << r.message;
  const MatrixXd A = MatrixXd(p.A);
  EXPECT_NEAR(p.q.dot(r.x), -1.0, 1e-9);
  EXPECT_LE((test::full_P(p) * r.x).lpNorm<Eigen::Infinity>(), 1e-8);
  if (A.rows() > 0) {
    const VectorXd neg_Ax = -(A * r.x);
    EXPECT_LE(test::cone_violation(p, neg_Ax, false), 1e-8);
  }
}

// tol: ‖Aᵀz‖∞ bound, 1e-8 for PrimalInfeasible, the reduced tolerance for AlmostPrimalInfeasible.
void expect_primal_certificate(const Problem& p, const Result& r, double tol = 1e-8) {
  ASSERT_EQ(r.status, tol > 1e-8 ? Status::AlmostPrimalInfeasible : Status::PrimalInfeasible)
      << to_string(r.status) << ": " << r.message;
  const MatrixXd A = MatrixXd(p.A);
  EXPECT_NEAR(p.b.dot(r.z), -1.0, 1e-9);
  EXPECT_LE((A.transpose() * r.z).lpNorm<Eigen::Infinity>(), tol);
  EXPECT_LE(test::cone_violation(p, r.z, true), 1e-9);
}

// Feasible rows: b = A x0 + s0, s0 in K's interior.
VectorXd feasible_b(Gen& g, const MatrixXd& A, const std::vector<Cone>& K) {
  return A * g.vector(static_cast<int>(A.cols())) + g.interior(K, false);
}

// P = GᵀG with G k×n (rank min(k, n)).
MatrixXd psd(Gen& g, int k, int n) {
  const MatrixXd G = g.matrix(k, n);
  return G.transpose() * G;
}

// Free variables with a cost: 1–3 of the n columns in no row of P or A, the others a feasible
// random QP or LP.
TEST(ConicClassification, FreeVariablesWithACostAreDualInfeasible) {
  Gen g(1701);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n_core = g.integer(1, 12), n_free = g.integer(1, 3), n = n_core + n_free;
    const int m = g.integer(1, 2 * n_core + 2);
    const int m_eq = g.integer(0, std::min({2, n_core - 1, m}));
    std::vector<int> cols(n);
    std::iota(cols.begin(), cols.end(), 0);
    std::shuffle(cols.begin(), cols.end(), g.rng);
    const auto K = g.cones(m, m_eq);
    MatrixXd A = MatrixXd::Zero(m, n), P = MatrixXd::Zero(n, n);
    const MatrixXd Ac = g.matrix(m, n_core);
    const MatrixXd Pc =
        trial % 2 ? psd(g, g.integer(1, n_core), n_core) : MatrixXd::Zero(n_core, n_core);
    for (int a = 0; a < n_core; ++a) {
      A.col(cols[a]) = Ac.col(a);
      for (int c = 0; c < n_core; ++c) P(cols[a], cols[c]) = Pc(a, c);
    }
    VectorXd q = g.vector(n);
    for (int f = n_core; f < n; ++f)
      q[cols[f]] = (g.integer(0, 1) ? 1.0 : -1.0) * g.uniform(0.1, 2.0);
    const Problem p = make_problem(P, q, A, feasible_b(g, A, K), K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend));
      Solver s;
      expect_dual_certificate(p, solve(s, p, backend));
    }
  }
}

// A line in a general direction: P = (GΠ)ᵀ(GΠ), A = A₀Π with Π = I − ddᵀ, qᵀd < 0, feasible rows.
TEST(ConicClassification, RankDeficientDataWithACostAlongTheNullDirectionAreDualInfeasible) {
  Gen g(1702);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 14), m = g.integer(1, 2 * n),
              m_eq = g.integer(0, std::min({2, n - 1, m}));
    VectorXd d = g.vector(n);
    d.normalize();
    const MatrixXd Proj = MatrixXd::Identity(n, n) - d * d.transpose();
    const auto K = g.cones(m, m_eq);
    const MatrixXd A = g.matrix(m, n) * Proj;
    const MatrixXd G = g.matrix(g.integer(1, n), n) * Proj;
    const MatrixXd P = trial % 3 ? MatrixXd(G.transpose() * G) : MatrixXd::Zero(n, n);
    VectorXd q = g.vector(n);
    q -= (q.dot(d) + g.uniform(0.1, 2.0)) * d;  // qᵀd ∈ [−2, −0.1]
    const Problem p = make_problem(P, q, A, feasible_b(g, A, K), K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend));
      Solver s;
      expect_dual_certificate(p, solve(s, p, backend));
    }
  }
}

// Linear programs with fewer rows than variables: generic q is not in range(Aᵀ), so the feasible
// problem is unbounded.
TEST(ConicClassification, LinearProgramsWithFewerRowsThanVariablesAreDualInfeasible) {
  Gen g(1703);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 20), m = g.integer(1, n - 1), m_eq = g.integer(0, std::min(2, m));
    const auto K = g.cones(m, m_eq);
    const MatrixXd A = g.matrix(m, n);
    const Problem p = make_problem(MatrixXd::Zero(n, n), g.vector(n), A, feasible_b(g, A, K), K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend));
      Solver s;
      expect_dual_certificate(p, solve(s, p, backend));
    }
  }
}

// No constraints: a singular (or zero) P with generic q is unbounded; a definite one is solved at
// x = −P⁻¹q.
TEST(ConicClassification, UnconstrainedProblemsAreDualInfeasibleOrSolvedInClosedForm) {
  Gen g(1704);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(1, 15);
    const int kind = trial % 3;  // 0 definite, 1 singular (zero for n = 1), 2 zero
    MatrixXd P = MatrixXd::Zero(n, n);
    if (kind == 0) P = psd(g, n + 2, n);
    if (kind == 1 && n > 1) P = psd(g, g.integer(1, n - 1), n);
    const VectorXd q = g.vector(n);
    const Problem p = make_problem(P, q, MatrixXd::Zero(0, n), VectorXd::Zero(0), {});
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend) + " n " + std::to_string(n));
      Solver s;
      const Result& r = solve(s, p, backend);
      if (kind != 0) {
        expect_dual_certificate(p, r);
      } else {
        ASSERT_EQ(r.status, Status::Solved) << to_string(r.status) << ": " << r.message;
        const VectorXd x = -P.ldlt().solve(q);
        EXPECT_LE((r.x - x).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + x.lpNorm<Eigen::Infinity>()));
      }
    }
  }
}

// Primal infeasible problems that also have a line of unbounded cost end PrimalInfeasible (the
// convention of docs/conic.md §Certificates): the conflict is a pair aᵀx ≤ β − 1, −aᵀx ≤ −β, or
// inconsistent equalities, with aᵀd = 0 for the line d.
TEST(ConicClassification, PrimalInfeasibleProblemsWithALineArePrimalInfeasible) {
  Gen g(1705);
  int strict = 0, total = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 12), m_other = g.integer(0, 2 * n);
    const bool equalities = trial % 2 == 1;
    VectorXd d = VectorXd::Zero(n);
    if (trial % 4 < 2) {
      d[g.integer(0, n - 1)] = 1.0;  // a free variable
    } else {
      d = g.vector(n);
      d.normalize();
    }
    const MatrixXd Proj = MatrixXd::Identity(n, n) - d * d.transpose();
    const VectorXd a = Proj * g.vector(n);
    const double beta = g.normal();
    // Conflict rows first: two zero-cone rows aᵀx = β, aᵀx = β + 1, or two orthant rows.
    std::vector<Cone> K = {{equalities ? ConeType::Zero : ConeType::Nonnegative, 2}};
    for (const Cone& c : g.cones(m_other, 0)) K.push_back(c);
    MatrixXd A(2 + m_other, n);
    VectorXd b(2 + m_other);
    if (equalities) {
      A.row(0) = a.transpose();
      A.row(1) = a.transpose();
      b[0] = beta;
      b[1] = beta + 1.0;
    } else {
      A.row(0) = a.transpose();
      A.row(1) = -a.transpose();
      b[0] = beta - 1.0;
      b[1] = -beta;
    }
    const std::vector<Cone> K_other(K.begin() + 1, K.end());
    const MatrixXd A_other = g.matrix(m_other, n) * Proj;
    A.bottomRows(m_other) = A_other;
    b.tail(m_other) = feasible_b(g, A_other, K_other);
    const MatrixXd G = g.matrix(g.integer(1, n), n) * Proj;
    const MatrixXd P = trial % 3 ? MatrixXd(G.transpose() * G) : MatrixXd::Zero(n, n);
    VectorXd q = g.vector(n);
    q -= (q.dot(d) + g.uniform(0.1, 2.0)) * d;
    const Problem p = make_problem(P, q, A, b, K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend) + (equalities ? " equalities" : " inequalities"));
      Solver s;
      const Result& r = solve(s, p, backend);
      ++total;
      if (r.status == Status::PrimalInfeasible || equalities) {
        ++strict;
        expect_primal_certificate(p, r);
      } else if (r.status == Status::AlmostPrimalInfeasible) {
        expect_primal_certificate(p, r, 5e-5);
      } else {
        // The feasibility solve (q = 0) did not certify infeasibility: the line stands.
        expect_dual_certificate(p, r);
      }
    }
  }
  // Equalities are always certified exactly; of the inequality conflicts the feasibility solve
  // leaves a few at reduced accuracy or undecided.
  EXPECT_GE(strict, total * 95 / 100);
}

// Inconsistent equality rows among other rows: A_eq has rank r below its row count and b_eq a
// component in A_eq's left null space; the other rows are feasible. The certificate lives on the
// equality rows alone.
TEST(ConicClassification, InconsistentEqualitiesAmongOtherRowsArePrimalInfeasible) {
  Gen g(1706);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 14), r = g.integer(1, std::min(n, 4)), m_eq = r + g.integer(1, 3);
    const int m_other = g.integer(1, 2 * n);
    const MatrixXd A_eq = g.matrix(m_eq, r) * g.matrix(r, n);  // rank r
    // b_eq = A_eq x0 + w, w ≠ 0 orthogonal to range(A_eq).
    const Eigen::JacobiSVD<MatrixXd> svd(A_eq, Eigen::ComputeFullU);
    const MatrixXd U_null = svd.matrixU().rightCols(m_eq - r);
    const VectorXd b_eq =
        A_eq * g.vector(n) + U_null * g.vector(m_eq - r).normalized() * g.uniform(0.01, 3.0);
    auto K = g.cones(m_eq + m_other, m_eq);
    const std::vector<Cone> K_other(K.begin() + 1, K.end());
    const MatrixXd A_other = g.matrix(m_other, n);
    MatrixXd A(m_eq + m_other, n);
    A << A_eq, A_other;
    VectorXd b(m_eq + m_other);
    b << b_eq, feasible_b(g, A_other, K_other);
    const MatrixXd P = trial % 2 ? psd(g, g.integer(1, n), n) : MatrixXd::Zero(n, n);
    const Problem p = make_problem(P, g.vector(n), A, b, K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend));
      Solver s;
      const Result& res = solve(s, p, backend);
      expect_primal_certificate(p, res);
      if (!res.message.empty()) {  // the least-squares certificate, not the iteration's
        EXPECT_EQ(res.z.tail(m_other).lpNorm<Eigen::Infinity>(), 0.0);
      }
    }
  }
}

// Rank-deficient [P; A] with q in range([P Aᵀ]) (q = −(P x₁ + Aᵀz₀), z₀ in K*'s interior, b with
// a strictly feasible point): a finite optimum, (almost) solved, its KKT conditions met.
TEST(ConicClassification, RankDeficientDataWithoutALineAreSolved) {
  Gen g(1707);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 14), m = g.integer(1, 2 * n),
              m_eq = g.integer(0, std::min({2, n - 2, m}));
    VectorXd d = g.vector(n);
    d.normalize();
    const MatrixXd Proj = MatrixXd::Identity(n, n) - d * d.transpose();
    const auto K = g.cones(m, m_eq);
    const MatrixXd A = g.matrix(m, n) * Proj;
    const MatrixXd G = g.matrix(g.integer(1, n), n) * Proj;
    const MatrixXd P = trial % 2 ? MatrixXd(G.transpose() * G) : MatrixXd::Zero(n, n);
    const VectorXd q = -(P * g.vector(n) + A.transpose() * g.interior(K, true));
    const Problem p = make_problem(P, q, A, feasible_b(g, A, K), K);
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE(tag(trial, backend));
      Solver s;
      const Result& r = solve(s, p, backend);
      // Classification must not misfire on these; accuracy at the end is the IPM's (the sparse
      // backend leaves an odd one at reduced accuracy), checked at the matching tolerance.
      ASSERT_TRUE(is_solved(r.status)) << to_string(r.status) << ": " << r.message;
      const double tol = r.status == Status::Solved ? 1e-7 : 1e-4;
      const test::KktErrors e = test::kkt_errors(p, r);
      const double scale = 1.0 + r.x.lpNorm<Eigen::Infinity>() + r.z.lpNorm<Eigen::Infinity>() +
                           p.q.lpNorm<Eigen::Infinity>() + p.b.lpNorm<Eigen::Infinity>();
      EXPECT_LE(e.primal, tol * scale);
      EXPECT_LE(e.dual, tol * scale);
      EXPECT_LE(std::max(e.s_cone, e.z_cone), tol * scale);
    }
  }
}

// P not positive semidefinite: setup throws InvalidProblem naming P; indefinite P with a
// negative eigenvalue down to 1e-6·‖P‖, and negative definite P.
TEST(ConicClassification, NonPositiveSemidefinitePIsRejectedAtSetup) {
  Gen g(1708);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(1, 15);
    MatrixXd P;
    if (trial % 2 == 0) {
      P = -psd(g, n + 1, n);
    } else {
      const Eigen::HouseholderQR<MatrixXd> qr(g.matrix(n, n));
      const MatrixXd Q = qr.householderQ();
      VectorXd lambda(n);
      for (int i = 0; i < n; ++i) lambda[i] = g.uniform(0.0, 2.0);
      lambda[g.integer(0, n - 1)] =
          -lambda.maxCoeff() * std::pow(10.0, -g.uniform(0.0, 6.0)) - 1e-300;
      P = Q * lambda.asDiagonal() * Q.transpose();
    }
    const MatrixXd A = -MatrixXd::Identity(n, n);
    const Problem p =
        make_problem(P, g.vector(n), A, VectorXd::Ones(n), {{ConeType::Nonnegative, n}});
    SCOPED_TRACE("trial " + std::to_string(trial));
    Solver s;
    try {
      s.setup(p);
      ADD_FAILURE() << "setup accepted P with eigenvalues "
                    << Eigen::SelfAdjointEigenSolver<MatrixXd>(P).eigenvalues().transpose();
    } catch (const InvalidProblem& e) {
      EXPECT_NE(std::string(e.what()).find("Problem.P is not positive semidefinite"),
                std::string::npos)
          << e.what();
    }
  }
}

// Positive semidefinite P, singular or with eigenvalues rounded to −1e-12·‖P‖, is accepted.
TEST(ConicClassification, SingularPositiveSemidefinitePIsAccepted) {
  Gen g(1709);
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = g.integer(2, 15);
    MatrixXd P = psd(g, g.integer(1, n - 1), n);
    if (trial % 2) {
      const Eigen::SelfAdjointEigenSolver<MatrixXd> es(P);
      VectorXd lambda = es.eigenvalues();
      lambda[0] = -1e-12 * lambda.cwiseAbs().maxCoeff();
      P = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
      P = 0.5 * (P + P.transpose()).eval();
    }
    const MatrixXd A = -MatrixXd::Identity(n, n);
    const Problem p =
        make_problem(P, g.vector(n), A, VectorXd::Ones(n), {{ConeType::Nonnegative, n}});
    SCOPED_TRACE("trial " + std::to_string(trial));
    Solver s;
    EXPECT_NO_THROW(s.setup(p));
  }
}

// update_P checks the necessary condition P_jj ≥ 0: a negative diagonal entry is invalid data.
TEST(ConicClassification, UpdateWithANegativeDiagonalEntryIsInvalidData) {
  const Problem p =
      make_problem(MatrixXd::Identity(2, 2), VectorXd::Ones(2), -MatrixXd::Identity(2, 2),
                   VectorXd::Ones(2), {{ConeType::Nonnegative, 2}});
  Solver s;
  s.setup(p);
  ASSERT_EQ(s.solve().status, Status::Solved);
  const double bad[] = {1.0, -0.5};
  EXPECT_FALSE(s.update_P(bad));
  EXPECT_EQ(s.solve().status, Status::InvalidData);
  const double good[] = {1.0, 0.0};
  EXPECT_TRUE(s.update_P(good));
  EXPECT_EQ(s.solve().status, Status::Solved);
}

// Above the dense workspace's size (docs/conic.md §Certificates) a variable in no row is still
// found: 600 variables, x_j ≥ 0 with cost 1 on 599 of them, the last free with cost −1.
TEST(ConicClassification, FreeVariableOfALargeProblemIsDualInfeasible) {
  const int n = 600, m = n - 1;
  Problem p;
  p.P.resize(n, n);
  p.q = VectorXd::Ones(n);
  p.q[n - 1] = -1.0;
  p.A.resize(m, n);
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < m; ++j) t.emplace_back(j, j, -1.0);
  p.A.setFromTriplets(t.begin(), t.end());
  p.b = VectorXd::Zero(m);
  p.cones = {{ConeType::Nonnegative, m}};
  Solver s;
  const Result& r = solve(s, p, Backend::Sparse);
  ASSERT_EQ(r.status, Status::DualInfeasible) << to_string(r.status) << ": " << r.message;
  EXPECT_NEAR(r.x[n - 1], 1.0, 1e-12);
  EXPECT_EQ(r.x.head(m).lpNorm<Eigen::Infinity>(), 0.0);
}

// The smallest line: minimise −x₂ subject to x₁ ≥ 0, certificate x = (0, 1).
TEST(ConicClassification, SmallestLineIsDualInfeasibleWithItsDirection) {
  MatrixXd A(1, 2);
  A << -1, 0;
  const Problem p = make_problem(MatrixXd::Zero(2, 2), (VectorXd(2) << 0, -1).finished(), A,
                                 VectorXd::Zero(1), {{ConeType::Nonnegative, 1}});
  for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
    SCOPED_TRACE(backend == Backend::Dense ? "dense" : "sparse");
    Solver s;
    const Result& r = solve(s, p, backend);
    expect_dual_certificate(p, r);
    EXPECT_NEAR(r.x[0], 0.0, 1e-12);
    EXPECT_NEAR(r.x[1], 1.0, 1e-12);
  }
}

// The classification path — least-squares certificates and the feasibility solve — allocates
// nothing and never throws: a line, inconsistent equalities, a line with a primal conflict and a
// ray the iteration finds, each re-solved through the update path.
TEST(ConicClassification, ClassificationPathAllocatesNothing) {
  MatrixXd A_line(1, 2);
  A_line << -1, 0;
  MatrixXd A_eq(4, 2);
  A_eq << 1, 1, 1, 1, -1, 0, 0, -1;
  MatrixXd A_both(3, 3);
  A_both << -1, 0, 0, 1, 0, 0, 0, -1, 0;  // x₁ ≥ 1, x₁ ≤ 0, x₂ ≥ 0; x₃ free
  const std::vector<std::pair<Problem, Status>> cases = {
      {make_problem(MatrixXd::Zero(2, 2), (VectorXd(2) << 0, -1).finished(), A_line,
                    VectorXd::Zero(1), {{ConeType::Nonnegative, 1}}),
       Status::DualInfeasible},
      {make_problem(MatrixXd::Zero(2, 2), VectorXd::Ones(2), A_eq,
                    (VectorXd(4) << 1, 2, 0, 0).finished(),
                    {{ConeType::Zero, 2}, {ConeType::Nonnegative, 2}}),
       Status::PrimalInfeasible},
      {make_problem(MatrixXd::Zero(3, 3), (VectorXd(3) << 0, 0, -1).finished(), A_both,
                    (VectorXd(3) << -1, 0, 0).finished(), {{ConeType::Nonnegative, 3}}),
       Status::PrimalInfeasible},
      {make_problem(MatrixXd::Zero(1, 1), -VectorXd::Ones(1), -MatrixXd::Ones(1, 1),
                    VectorXd::Zero(1), {{ConeType::Nonnegative, 1}}),
       Status::DualInfeasible},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto& [p, expected] = cases[k];
    for (const Backend backend : {Backend::Dense, Backend::Sparse}) {
      SCOPED_TRACE("case " + std::to_string(k) +
                   (backend == Backend::Dense ? " dense" : " sparse"));
      Solver s;
      ASSERT_EQ(solve(s, p, backend).status, expected);
      testing::AllocationCounter counter;
      const std::span<const double> q(p.q.data(), static_cast<std::size_t>(p.q.size()));
      ASSERT_TRUE(s.update_q(q));
      const Result& r = s.solve();
      EXPECT_EQ(counter.count(), 0u);
      EXPECT_EQ(r.status, expected) << to_string(r.status) << ": " << r.message;
    }
  }
}

}  // namespace
}  // namespace hoclbf::conic
