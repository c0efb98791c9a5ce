// Internal kernels of the conic layer against independent references: the length-grouped
// sparse gathers (src/conic/row_buckets.hpp) against a plain loop over each row, and the SOC
// scaling kernels, specialised on the block dimension (src/conic/soc_dim.hpp), against the dense
// Nesterov–Todd matrices of docs/conic.md §Scaling for dimensions on both sides of the
// specialisation (2 and 5+ run-time, 3 and 4 compile-time).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "cones.hpp"
#include "equilibration.hpp"
#include "row_buckets.hpp"

namespace hoclbf::conic::detail {
namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// A compressed structure of `rows` rows over `cols` columns with random entries in [−3, 3]:
// row lengths 0 … 9 cover every bucket, the empty rows and the rows longer than
// kMaxBucketLength.
struct RandomRows {
  std::vector<int> ptr = {0}, idx;
  std::vector<double> v;
  RandomRows(std::mt19937& rng, int rows, int cols) {
    std::uniform_real_distribution<double> val(-3.0, 3.0);
    for (int r = 0; r < rows; ++r) {
      for (int q = 0; q < r % 10; ++q) {
        idx.push_back(static_cast<int>(rng() % cols));
        v.push_back(val(rng));
      }
      ptr.push_back(static_cast<int>(idx.size()));
    }
  }
};

std::vector<double> random_values(std::mt19937& rng, int len) {
  std::uniform_real_distribution<double> val(-3.0, 3.0);
  std::vector<double> v(len);
  for (double& e : v) e = val(rng);
  return v;
}

// Zero rows, an orthant of `orthant_rows` rows and SOC blocks on both sides of the dimension
// specialisation (3 and 4 compile-time, 6 run-time).
ConeLayout mixed_layout(int orthant_rows) {
  return make_cone_layout({{ConeType::Zero, 2},
                           {ConeType::Nonnegative, orthant_rows},
                           {ConeType::SecondOrder, 3},
                           {ConeType::SecondOrder, 4},
                           {ConeType::SecondOrder, 6}});
}

// A strictly interior point of every Nonnegative and SOC block of L (margin ≥ 0.1), zero-cone
// rows included with positive entries (they are never read as cone members).
std::vector<double> interior_of(const ConeLayout& L, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> v(L.m);
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    const int off = L.offsets[c], d = L.cones[c].dim;
    if (L.cones[c].type != ConeType::SecondOrder) {
      for (int i = off; i < off + d; ++i) v[i] = 1.1 + unit(rng);
      continue;
    }
    double tail = 0.0;
    for (int i = 1; i < d; ++i) {
      v[off + i] = unit(rng);
      tail += v[off + i] * v[off + i];
    }
    v[off] = std::sqrt(tail) + 1.1 + unit(rng);
  }
  return v;
}

TEST(ConicKernels, RowBucketGatherEqualsPlainRowLoopBitwise) {
  std::mt19937 rng(7);
  const int rows = 60, cols = 12;
  const RandomRows a(rng, rows, cols);
  const std::vector<int>& ptr = a.ptr;
  const std::vector<int>& idx = a.idx;
  const std::vector<double>& v = a.v;
  const std::vector<double> x = random_values(rng, cols), init = random_values(rng, rows);

  RowBuckets buckets;
  buckets.setup(ptr.data(), rows);
  std::vector<double> out(rows, -1.0);
  buckets.gather(
      idx.data(), v.data(), x.data(), out.data(), [&](int r) { return init[r]; },
      [](double acc, double t) { return acc - t; });
  for (int r = 0; r < rows; ++r) {
    double acc = init[r];
    for (int p = ptr[r]; p < ptr[r + 1]; ++p) acc -= v[p] * x[idx[p]];
    EXPECT_TRUE(same_bits(out[r], acc)) << "row " << r << ": " << out[r] << " vs " << acc;
  }
}

TEST(ConicKernels, PairedRowBucketGatherEqualsTwoGathersBitwise) {
  std::mt19937 rng(11);
  const int rows = 60, cols = 12;
  const RandomRows a(rng, rows, cols);
  const std::vector<int>& ptr = a.ptr;
  const std::vector<int>& idx = a.idx;
  const std::vector<double>& v = a.v;
  const std::vector<double> x1 = random_values(rng, cols), x2 = random_values(rng, cols);
  const std::vector<double> init1 = random_values(rng, rows), init2 = random_values(rng, rows);
  RowBuckets buckets;
  buckets.setup(ptr.data(), rows);
  const auto add = [](double acc, double t) { return acc + t; };
  std::vector<double> one1(rows), one2(rows), pair1(rows, -1.0), pair2(rows, -1.0);
  buckets.gather(
      idx.data(), v.data(), x1.data(), one1.data(), [&](int r) { return init1[r]; }, add);
  buckets.gather(
      idx.data(), v.data(), x2.data(), one2.data(), [&](int r) { return init2[r]; }, add);
  buckets.gather2(
      idx.data(), v.data(), x1.data(), x2.data(), pair1.data(), pair2.data(),
      [&](int r) { return init1[r]; }, [&](int r) { return init2[r]; }, add);
  for (int r = 0; r < rows; ++r) {
    EXPECT_TRUE(same_bits(pair1[r], one1[r])) << "row " << r;
    EXPECT_TRUE(same_bits(pair2[r], one2[r])) << "row " << r;
  }
}

// Ruiz passes of Equilibration::compute on `p` with the given early-stop tolerance.
int ruiz_passes(const Problem& p, double tolerance) {
  const ConeLayout L = make_cone_layout(p.cones);
  Equilibration eq;
  eq.setup(p, L);
  Settings st;
  st.equilibrate_tolerance = tolerance;
  eq.compute(p, L, st);
  return eq.passes;
}

Problem identity_problem(int n) {
  Problem p;
  p.P.resize(n, n);
  p.P.setIdentity();
  p.A.resize(n, n);
  p.A.setIdentity();
  p.q = Eigen::VectorXd::Ones(n);
  p.b = Eigen::VectorXd::Ones(n);
  p.cones = {{ConeType::Nonnegative, n}};
  return p;
}

TEST(ConicEquilibration, RuizOnAlreadyEquilibratedDataStopsAfterOnePass) {
  // [P Aᵀ; A 0] = [I I; I 0] has unit column norms: the first pass changes no scale.
  EXPECT_EQ(ruiz_passes(identity_problem(3), 0.1), 1);
}

TEST(ConicEquilibration, RuizWithoutToleranceRunsEveryPass) {
  EXPECT_EQ(ruiz_passes(identity_problem(3), 0.0), Settings{}.equilibrate_max_iter);
}

TEST(ConicEquilibration, RuizOnBadlyScaledDataStopsOnceConverged) {
  // Entries spanning 1e-2 … 1e2: the first passes change the scales by far more than 10 %, so
  // the stop is a convergence test and not a first-pass exit.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> e(-2.0, 2.0);
  const int n = 6, m = 9;
  Problem p;
  std::vector<Eigen::Triplet<double>> ta;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j)
      if ((i + j) % 3 == 0) ta.emplace_back(i, j, std::pow(10.0, e(rng)));
  p.A.resize(m, n);
  p.A.setFromTriplets(ta.begin(), ta.end());
  p.P.resize(n, n);
  for (int j = 0; j < n; ++j) p.P.insert(j, j) = std::pow(10.0, e(rng));
  p.P.makeCompressed();
  p.q = Eigen::VectorXd::Ones(n);
  p.b = Eigen::VectorXd::Ones(m);
  p.cones = {{ConeType::Nonnegative, m}};
  const int passes = ruiz_passes(p, 0.1);
  EXPECT_GT(passes, 1);
  EXPECT_LT(passes, Settings{}.equilibrate_max_iter);
}

// A strictly interior point of the SOC of dimension d.
Eigen::VectorXd interior_point(std::mt19937& rng, int d) {
  std::normal_distribution<double> g;
  Eigen::VectorXd v(d);
  for (int i = 1; i < d; ++i) v[i] = g(rng);
  v[0] = v.tail(d - 1).norm() + 0.1 + std::abs(g(rng));
  return v;
}

// One SOC block of dimension d = GetParam() with its scaling workspace.
class ConicSocKernels : public ::testing::TestWithParam<int> {
 protected:
  const int d = GetParam();
  const ConeLayout L = make_cone_layout({{ConeType::SecondOrder, d}});
  ConeWork w;
  void SetUp() override { w.resize(L); }
};

TEST_P(ConicSocKernels, ScalingMatchesDenseNesterovToddMatrices) {
  std::mt19937 rng(100 + d);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd s = interior_point(rng, d), z = interior_point(rng, d);
    ASSERT_TRUE(update_scaling(L, s.data(), z.data(), w));
    // Dense W = η [w̄₀ w̄₁ᵀ; w̄₁ I + w̄₁w̄₁ᵀ/(1 + w̄₀)] and the NT property W z = W⁻¹ s (= λ).
    const Eigen::Map<const Eigen::VectorXd> wb(w.soc_w.data(), d);
    Eigen::MatrixXd W(d, d);
    W(0, 0) = wb[0];
    W.block(0, 1, 1, d - 1) = wb.tail(d - 1).transpose();
    W.block(1, 0, d - 1, 1) = wb.tail(d - 1);
    W.block(1, 1, d - 1, d - 1) = Eigen::MatrixXd::Identity(d - 1, d - 1) +
                                  wb.tail(d - 1) * wb.tail(d - 1).transpose() / (1.0 + wb[0]);
    W *= w.eta[0];
    const Eigen::VectorXd lambda_dense = W * z;
    const Eigen::VectorXd lambda_from_s = W.inverse() * s;
    const Eigen::Map<const Eigen::VectorXd> lambda(w.lambda.data(), d);
    const double scale = 1.0 + lambda_dense.norm();
    EXPECT_LT((lambda - lambda_dense).norm(), 1e-12 * scale) << "d = " << d;
    EXPECT_LT((lambda_dense - lambda_from_s).norm(), 1e-10 * scale) << "d = " << d;

    const Eigen::VectorXd v = Eigen::VectorXd::Random(d);
    const Eigen::VectorXd u = Eigen::VectorXd::Random(d);
    Eigen::VectorXd Wv(d), WinvWv(d), minus_u_Hv(d);
    mul_W(L, w, v.data(), Wv.data());
    mul_Winv(L, w, Wv.data(), WinvWv.data());
    neg_sum_H(L, w, u.data(), v.data(), minus_u_Hv.data());
    const Eigen::VectorXd Hv = -minus_u_Hv - u;
    EXPECT_LT((Wv - W * v).norm(), 1e-12 * (1.0 + (W * v).norm())) << "d = " << d;
    EXPECT_LT((WinvWv - v).norm(), 1e-10 * (1.0 + v.norm())) << "d = " << d;
    EXPECT_LT((Hv - W * (W * v)).norm(), 1e-11 * (1.0 + (W * W * v).norm())) << "d = " << d;
    EXPECT_NEAR(quad_H(L, w, v.data()), v.dot(W * (W * v)), 1e-11 * (1.0 + v.squaredNorm()))
        << "d = " << d;
  }
}

TEST_P(ConicSocKernels, JordanDivisionInvertsJordanProduct) {
  std::mt19937 rng(200 + d);
  const Eigen::VectorXd s = interior_point(rng, d), z = interior_point(rng, d);
  ASSERT_TRUE(update_scaling(L, s.data(), z.data(), w));
  const Eigen::Map<const Eigen::VectorXd> lambda(w.lambda.data(), d);
  const Eigen::VectorXd v = Eigen::VectorXd::Random(d);
  Eigen::VectorXd x(d), back(d);
  jordan_div(L, w, v.data(), x.data());
  jordan_prod(L, lambda.data(), x.data(), back.data());
  EXPECT_LT((back - v).norm(), 1e-10 * (1.0 + v.norm())) << "d = " << d;
}

TEST_P(ConicSocKernels, StepLengthReachesTheConeBoundary) {
  std::mt19937 rng(300 + d);
  const Eigen::VectorXd v = interior_point(rng, d);
  Eigen::VectorXd dv = -v;
  dv[0] -= 1.0;  // leaves the cone at some α < 1
  const double a = step_length_cone(L, v.data(), dv.data(), 1e300);
  ASSERT_GT(a, 0.0);
  ASSERT_LT(a, 1.0);
  const Eigen::VectorXd at = v + a * dv;
  EXPECT_NEAR(at[0], at.tail(d - 1).norm(), 1e-12 * (1.0 + v.norm())) << "d = " << d;
}

// The paired step length of s and z must be the smaller of the two single ones bit for bit
// (the IPM's iterates depend on it), over an orthant longer than one 64-row chunk, SOC blocks
// on both sides of the dimension specialisation, directions that leave and that stay inside,
// and NaN direction entries (ignored by both forms).
TEST(ConicKernels, PairedStepLengthEqualsSmallerOfTwoSingleStepLengthsBitwise) {
  const ConeLayout L = mixed_layout(70);
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<double> s = interior_of(L, rng), z = interior_of(L, rng);
    std::vector<double> ds(L.m), dz(L.m);
    // Small directions stay inside; one block of s or of z (cycling over the blocks) gets a
    // large one, so that every block's step in turn is the binding one.
    for (int i = 0; i < L.m; ++i) {
      ds[i] = 0.05 * unit(rng);
      dz[i] = 0.05 * unit(rng);
    }
    const std::size_t block = 1 + static_cast<std::size_t>(trial) % (L.cones.size() - 1);
    std::vector<double>& big = (trial / 4) % 2 == 0 ? ds : dz;
    for (int i = L.offsets[block]; i < L.offsets[block] + L.cones[block].dim; ++i)
      big[i] = 4.0 * unit(rng);
    if (trial % 7 == 0) ds[static_cast<std::size_t>(trial) % L.m] = std::nan("");
    if (trial % 11 == 0) dz[static_cast<std::size_t>(trial * 3) % L.m] = std::nan("");
    const double alpha_max = trial % 2 == 0 ? 1e300 : 0.7;
    const double one_by_one = step_length_cone(L, z.data(), dz.data(),
                                               step_length_cone(L, s.data(), ds.data(), alpha_max));
    const double paired = step_length_pair(L, s.data(), ds.data(), z.data(), dz.data(), alpha_max);
    EXPECT_TRUE(same_bits(paired, one_by_one))
        << "trial " << trial << ": " << paired << " vs " << one_by_one;
  }
}

// The corrector's fused cone pass must give bit for bit what the separate kernels give one after
// another (mul_Winv, mul_W, jordan_prod, the sum, add_identity, jordan_div, mul_W and the
// right-hand-side loop): the IPM's iterates depend on it.
TEST(ConicKernels, FusedCorrectorRightHandSideEqualsSeparateKernelsBitwise) {
  const ConeLayout L = mixed_layout(23);
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<double> s = interior_of(L, rng), z = interior_of(L, rng);
    ConeWork w;
    w.resize(L);
    ASSERT_TRUE(update_scaling(L, s.data(), z.data(), w));
    const std::vector<double> ds_a = random_values(rng, L.m), dz_a = random_values(rng, L.m),
                              rz = random_values(rng, L.m), d_s0 = random_values(rng, L.m);
    const double shift = -0.1 * (1.0 + unit(rng)), eta = 0.5 + 0.5 * unit(rng);

    std::vector<double> d_s = d_s0, t1(L.m), t2(L.m), t3(L.m), rhs_z(L.m);
    mul_Winv(L, w, ds_a.data(), t1.data());
    mul_W(L, w, dz_a.data(), t2.data());
    jordan_prod(L, t1.data(), t2.data(), t3.data());
    for (int i = 0; i < L.m; ++i) d_s[i] += t3[i];
    add_identity(L, shift, d_s.data());
    jordan_div(L, w, d_s.data(), t1.data());
    mul_W(L, w, t1.data(), t2.data());
    for (int i = 0; i < L.m; ++i) rhs_z[i] = -eta * rz[i] + t2[i];

    std::vector<double> f_d_s = d_s0, f_t1(L.m), f_t2(L.m), f_t3(L.m), f_rhs_z(L.m);
    corrector_rhs(L, w, ds_a.data(), dz_a.data(), shift, eta, rz.data(), f_d_s.data(), f_t1.data(),
                  f_t2.data(), f_t3.data(), f_rhs_z.data());
    for (int i = 0; i < L.m; ++i) {
      EXPECT_TRUE(same_bits(f_d_s[i], d_s[i])) << "trial " << trial << ", d_s row " << i;
      EXPECT_TRUE(same_bits(f_t2[i], t2[i])) << "trial " << trial << ", W(λ \\ d_s) row " << i;
      EXPECT_TRUE(same_bits(f_rhs_z[i], rhs_z[i])) << "trial " << trial << ", rhs_z row " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothSidesOfTheSpecialisation, ConicSocKernels,
                         ::testing::Values(2, 3, 4, 5, 8));

}  // namespace
}  // namespace hoclbf::conic::detail
