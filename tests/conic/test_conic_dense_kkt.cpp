// Dense KKT backend (src/conic/kkt_dense.*) through the KktSolver seam: its solutions of the
// unregularised K₀ = [P Aᵀ; A −H] against a dense LU of K₀, for the unrolled factor kernel
// (reduced size ≤ kFixedMax), the run-time-size kernel, and a large static regularisation
// that the reduced perturbation step plus K₀ refinement must remove (kkt.hpp contract).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "cones.hpp"
#include "kkt_dense.hpp"

namespace hoclbf::conic::detail {
namespace {

struct Case {
  SparseMatrix P, A;
  ConeLayout layout;
  std::vector<double> h, eta2, w, H;  // scaling storage behind ConeScaling
  ConeScaling view() const { return {h, eta2, w, H}; }
};

// Random problem with n variables, n_zero equality rows, n_nonneg orthant rows and SOC blocks,
// plus a random interior NT scaling (h > 0; w̄ᵀJw̄ = 1, H = η²(2w̄w̄ᵀ − J)).
Case make_case(int n, int n_zero, int n_nonneg, const std::vector<int>& soc, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.1, 10.0);
  Case c;
  std::vector<Cone> cones;
  if (n_zero) cones.push_back({ConeType::Zero, n_zero});
  if (n_nonneg) cones.push_back({ConeType::Nonnegative, n_nonneg});
  for (int d : soc) cones.push_back({ConeType::SecondOrder, d});
  c.layout = make_cone_layout(cones);
  const ConeLayout& L = c.layout;
  const int m = L.m;
  // P = BᵀB with some zero columns (singular P); A sparse with one guaranteed entry per row and
  // distinct pivot columns on the equality rows (full row rank, K₀ nonsingular).
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n / 2 + 1, n);
  for (int i = 0; i < B.rows(); ++i)
    for (int j = 0; j < n; j += 2) B(i, j) = u(gen);
  const Eigen::MatrixXd Pd = B.transpose() * B;
  std::vector<Eigen::Triplet<double>> tp, ta;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i)
      if (Pd(i, j) != 0.0) tp.emplace_back(i, j, Pd(i, j));
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j)
      if (u(gen) > 0.6 && j != i % n) ta.emplace_back(i, j, u(gen));
    ta.emplace_back(i, i % n, i < n_zero ? 3.0 : 1.0);
  }
  c.P.resize(n, n);
  c.P.setFromTriplets(tp.begin(), tp.end());
  c.P.makeCompressed();
  c.A.resize(m, n);
  c.A.setFromTriplets(ta.begin(), ta.end());
  c.A.makeCompressed();
  c.h.assign(m, 0.0);
  for (int i = n_zero; i < n_zero + n_nonneg; ++i) c.h[i] = pos(gen);
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k];
    const double e2 = pos(gen);
    c.eta2.push_back(e2);
    std::vector<double> w(d);
    double nrm = 0.0;
    for (int i = 1; i < d; ++i) {
      w[i] = 2.0 * u(gen);
      nrm += w[i] * w[i];
    }
    w[0] = std::sqrt(1.0 + nrm);
    c.w.insert(c.w.end(), w.begin(), w.end());
    for (int col = 0; col < d; ++col)
      for (int r = 0; r < d; ++r)
        c.H.push_back(e2 * (2.0 * w[r] * w[col] + (r == col ? (r == 0 ? -1.0 : 1.0) : 0.0)));
  }
  return c;
}

Eigen::MatrixXd dense_K0(const Case& c) {
  const int n = static_cast<int>(c.P.rows()), m = c.layout.m;
  const Eigen::MatrixXd U = Eigen::MatrixXd(c.P), A = Eigen::MatrixXd(c.A);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = U + U.transpose();
  K.topLeftCorner(n, n).diagonal() = U.diagonal();
  K.bottomLeftCorner(m, n) = A;
  K.topRightCorner(n, m) = A.transpose();
  for (int i = 0; i < m; ++i) K(n + i, n + i) = -c.h[i];
  for (int k = 0; k < c.layout.num_soc; ++k) {
    const int d = c.layout.soc_dim[k], r = n + c.layout.soc_row[k];
    K.block(r, r, d, d) =
        -Eigen::Map<const Eigen::MatrixXd>(c.H.data() + c.layout.soc_dense_offset[k], d, d);
  }
  return K;
}

// setup, update_scaling and factor of the case; true when all three succeed.
bool factor_case(DenseKkt& kkt, const Case& c, const KktSettings& settings) {
  return kkt.setup(c.P, c.A, c.layout, settings) == KktStatus::Ok &&
         kkt.update_scaling(c.view()) == KktStatus::Ok && kkt.factor() == KktStatus::Ok;
}

// max relative error of the backend's [dx; dz] against LU(K₀) over a few right-hand sides.
double worst_error(const Case& c, const KktSettings& settings) {
  const int n = static_cast<int>(c.P.rows()), m = c.layout.m;
  DenseKkt kkt;
  EXPECT_TRUE(factor_case(kkt, c, settings));
  const auto lu = dense_K0(c).partialPivLu();
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int t = 0; t < 5; ++t) {
    Eigen::VectorXd rhs(n + m), out(n + m);
    for (int i = 0; i < n + m; ++i) rhs[i] = u(gen);
    EXPECT_EQ(kkt.solve(std::span<const double>(rhs.data(), n),
                        std::span<const double>(rhs.data() + n, m),
                        std::span<double>(out.data(), n), std::span<double>(out.data() + n, m)),
              KktStatus::Ok);
    const Eigen::VectorXd ref = lu.solve(rhs);
    worst = std::max(worst, (out - ref).norm() / ref.norm());
  }
  return worst;
}

TEST(ConicDenseKkt, UnrolledKernelSizeSolvesUnregularisedSystem) {
  // Reduced size n + m_eq = 9 ≤ kFixedMax: the fully unrolled LDLᵀ kernel.
  const Case c = make_case(8, 1, 10, {4, 3}, 1);
  EXPECT_LT(worst_error(c, KktSettings{}), 1e-10);
}

TEST(ConicDenseKkt, UnrolledKernelSizesAboveSixteenSolveUnregularisedSystems) {
  // Reduced sizes 17 … kFixedMax (the rocket's control step is 17): unrolled kernels whose
  // padded leading dimension (20) exceeds the size, and which read M past its last column.
  for (int n = 17; n <= 20; ++n) {
    const Case c = make_case(n, 0, n + 8, {4, 4}, static_cast<unsigned>(n));
    EXPECT_LT(worst_error(c, KktSettings{}), 1e-10) << "n = " << n;
  }
}

TEST(ConicDenseKkt, RunTimeKernelSizeSolvesUnregularisedSystem) {
  // Reduced size 20 + 2 = 22 > kFixedMax: the run-time-size kernel.
  const Case c = make_case(20, 2, 25, {4, 4, 3}, 2);
  EXPECT_LT(worst_error(c, KktSettings{}), 1e-10);
}

TEST(ConicDenseKkt, RefinementRemovesLargeStaticRegularisation) {
  // ε = 1e-4 makes the factor visibly that of another matrix; the exact reduced perturbation
  // step and the K₀ refinement must still deliver K₀'s solution.
  const Case c = make_case(8, 1, 10, {4, 3}, 3);
  KktSettings settings;
  settings.static_regularization_constant = 1e-4;
  settings.iterative_refinement_max_iter = 50;
  settings.iterative_refinement_stop_ratio = 1.0;
  EXPECT_LT(worst_error(c, settings), 1e-10);
  KktSettings no_refinement = settings;
  no_refinement.iterative_refinement = false;
  EXPECT_GT(worst_error(c, no_refinement), 1e-8);  // the regularisation is visible unrefined
}

// solve2 against two solve() calls on a fresh factor each, bitwise (kkt.hpp: same answers).
void expect_paired_solve_is_two_solves(const Case& c, const KktSettings& settings) {
  const int n = static_cast<int>(c.P.rows()), m = c.layout.m;
  DenseKkt one, pair;
  ASSERT_TRUE(factor_case(one, c, settings));
  ASSERT_TRUE(factor_case(pair, c, settings));
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd r1(n + m), r2(n + m), a1(n + m), a2(n + m), b1(n + m), b2(n + m);
  for (int i = 0; i < n + m; ++i) {
    r1[i] = u(gen);
    r2[i] = u(gen);
  }
  const auto in_x = [&](const Eigen::VectorXd& v) { return std::span<const double>(v.data(), n); };
  const auto in_z = [&](const Eigen::VectorXd& v) {
    return std::span<const double>(v.data() + n, m);
  };
  const auto out_x = [&](Eigen::VectorXd& v) { return std::span<double>(v.data(), n); };
  const auto out_z = [&](Eigen::VectorXd& v) { return std::span<double>(v.data() + n, m); };
  ASSERT_EQ(one.solve(in_x(r1), in_z(r1), out_x(a1), out_z(a1)), KktStatus::Ok);
  ASSERT_EQ(one.solve(in_x(r2), in_z(r2), out_x(a2), out_z(a2)), KktStatus::Ok);
  ASSERT_EQ(pair.solve2(in_x(r1), in_z(r1), out_x(b1), out_z(b1), in_x(r2), in_z(r2), out_x(b2),
                        out_z(b2)),
            KktStatus::Ok);
  for (int i = 0; i < n + m; ++i) {
    EXPECT_EQ(std::memcmp(&a1[i], &b1[i], sizeof(double)), 0) << "first, entry " << i;
    EXPECT_EQ(std::memcmp(&a2[i], &b2[i], sizeof(double)), 0) << "second, entry " << i;
  }
}

TEST(ConicDenseKkt, PairedSolveGivesBitwiseTheAnswersOfTwoSolves) {
  expect_paired_solve_is_two_solves(make_case(8, 1, 10, {4, 3}, 4), KktSettings{});
}

TEST(ConicDenseKkt, PairedSolveWithRefinementGivesBitwiseTheAnswersOfTwoSolves) {
  // A large static ε: both answers go through the perturbation step and the K₀ refinement.
  KktSettings settings;
  settings.static_regularization_constant = 1e-4;
  expect_paired_solve_is_two_solves(make_case(8, 1, 10, {4, 3}, 5), settings);
}

TEST(ConicDenseKkt, PairedSolveAtRunTimeKernelSizeGivesBitwiseTheAnswersOfTwoSolves) {
  expect_paired_solve_is_two_solves(make_case(20, 2, 25, {4, 4, 3}, 6), KktSettings{});
}

// ‖rhs − K₀·answer‖∞ of one solve with the given refinement floor.
double k0_residual_with_floor(const Case& c, const KktSettings& settings, double floor) {
  const int n = static_cast<int>(c.P.rows()), m = c.layout.m;
  DenseKkt kkt;
  EXPECT_TRUE(factor_case(kkt, c, settings));
  kkt.set_refinement_floor(floor);
  std::mt19937 gen(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd rhs(n + m), out(n + m);
  for (int i = 0; i < n + m; ++i) rhs[i] = u(gen);
  EXPECT_EQ(
      kkt.solve(std::span<const double>(rhs.data(), n), std::span<const double>(rhs.data() + n, m),
                std::span<double>(out.data(), n), std::span<double>(out.data() + n, m)),
      KktStatus::Ok);
  return (rhs - dense_K0(c) * out).lpNorm<Eigen::Infinity>();
}

TEST(ConicDenseKkt, RefinementStopsAtTheFloorTheSolverSets) {
  // ε = 1e-4 leaves an unrefined K₀ residual far above 1e-12: without a floor the refinement
  // reaches the fixed tolerance, with a floor of 1e-3 it stops at or below the floor, earlier.
  const Case c = make_case(8, 1, 10, {4, 3}, 3);
  KktSettings settings;
  settings.static_regularization_constant = 1e-4;
  settings.iterative_refinement_max_iter = 50;
  settings.iterative_refinement_stop_ratio = 1.0;
  const double full = k0_residual_with_floor(c, settings, 0.0);
  const double floored = k0_residual_with_floor(c, settings, 1e-3);
  EXPECT_LT(full, 1e-11);
  EXPECT_LE(floored, 1e-3);
  EXPECT_GT(floored, 10.0 * full);
}

}  // namespace
}  // namespace hoclbf::conic::detail
