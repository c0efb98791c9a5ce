// Dense KKT backend (src/conic/kkt_dense.*) through the KktSolver seam: its solutions of the
// unregularised K₀ = [P Aᵀ; A −H] against a dense LU of K₀, for the unrolled factor kernel
// (reduced size ≤ kFixedMax), the run-time-size kernel, and a large static regularisation
// that the reduced perturbation step plus K₀ refinement must remove (kkt.hpp contract).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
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

// max relative error of the backend's [dx; dz] against LU(K₀) over a few right-hand sides.
double worst_error(const Case& c, const KktSettings& settings) {
  const int n = static_cast<int>(c.P.rows()), m = c.layout.m;
  DenseKkt kkt;
  EXPECT_EQ(kkt.setup(c.P, c.A, c.layout, settings), KktStatus::Ok);
  EXPECT_EQ(kkt.update_scaling(c.view()), KktStatus::Ok);
  EXPECT_EQ(kkt.factor(), KktStatus::Ok);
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

}  // namespace
}  // namespace hoclbf::conic::detail
