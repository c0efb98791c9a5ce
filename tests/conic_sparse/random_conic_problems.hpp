// Random conic programs with a known primal–dual interior point, for the sparse-backend
// tests and benchmarks (tests/conic_sparse, bench/conic_sparse).
//
//   auto prob = hoclbf::conic::testing::random_sparse_qp_socp({.n = 800, .seed = 3});
//   auto scvx = hoclbf::conic::testing::staircase_socp({.nodes = 50});   // SCvx-shaped
//
// Feasible and bounded by construction: pick x₀, s₀ ∈ int K, z₀ ∈ int K* and set
// b = A x₀ + s₀, q = −P x₁ − Aᵀ z₀ (any x₁), so (x₀, s₀) is strictly primal feasible and
// (x₁, z₀) dual feasible; by weak duality an optimum exists (strong duality by Slater).
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::conic::testing {

namespace detail_gen {

// A point strictly inside cone `c` (also inside its dual: all cones here are self-dual).
inline void interior_point(const Cone& c, double* out, std::mt19937& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 2.0);
  if (c.type == ConeType::Zero) {
    for (int i = 0; i < c.dim; ++i) out[i] = 0.0;
  } else if (c.type == ConeType::Nonnegative) {
    for (int i = 0; i < c.dim; ++i) out[i] = pos(gen);
  } else {
    double sq = 0.0;
    for (int i = 1; i < c.dim; ++i) {
      out[i] = u(gen);
      sq += out[i] * out[i];
    }
    out[0] = std::sqrt(sq) + pos(gen);
  }
}

inline void finish_feasible(Problem& prob, std::mt19937& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = static_cast<int>(prob.A.cols()), m = static_cast<int>(prob.A.rows());
  Eigen::VectorXd x0(n), x1(n), s0(m), z0(m);
  for (int j = 0; j < n; ++j) {
    x0[j] = u(gen);
    x1[j] = u(gen);
  }
  int row = 0;
  for (const Cone& c : prob.cones) {
    interior_point(c, s0.data() + row, gen);
    interior_point(c, z0.data() + row, gen);
    if (c.type == ConeType::Zero) {
      for (int i = 0; i < c.dim; ++i) z0[row + i] = u(gen);  // free dual on equalities
    }
    row += c.dim;
  }
  prob.b = prob.A * x0 + s0;
  const Eigen::VectorXd Px1 = prob.P.selfadjointView<Eigen::Upper>() * x1;
  prob.q = -Px1 - prob.A.transpose() * z0;
}

inline SparseMatrix from_triplets(int rows, int cols,
                                  const std::vector<Eigen::Triplet<double>>& t) {
  SparseMatrix M(rows, cols);
  M.setFromTriplets(t.begin(), t.end());
  M.makeCompressed();
  return M;
}

}  // namespace detail_gen

struct RandomSparseOptions {
  int n = 200;            ///< variables
  int zero_rows = 10;     ///< equality rows (each gets its own pivot column: full row rank)
  int nonneg_rows = 150;  ///< orthant rows
  int soc_count = 20;     ///< second-order cones, dimensions 3…6
  int per_row = 4;        ///< random nonzeros per row of A
  int p_factor_rows = 0;  ///< P = FᵀF with this many sparse rows (0: n/2)
  int bandwidth = 0;      ///< > 0: row i's columns lie within ±bandwidth of i·n/m (banded)
  unsigned seed = 1;
};

/// Random sparse QP/SOCP: P = FᵀF + 0.1·I (F sparse), A with `per_row` random entries per row.
inline Problem random_sparse_qp_socp(const RandomSparseOptions& o) {
  std::mt19937 gen(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> any_col(0, o.n - 1), soc_dim(3, 6);
  std::uniform_int_distribution<int> offset(-o.bandwidth, o.bandwidth);
  // A column for row `r` of `rows`: anywhere, or in a band around the matching diagonal.
  auto col = [&](int r, int rows) {
    if (o.bandwidth <= 0) return any_col(gen);
    const int c = static_cast<int>(static_cast<long long>(r) * o.n / rows) + offset(gen);
    return std::clamp(c, 0, o.n - 1);
  };
  Problem prob;
  prob.cones.push_back({ConeType::Zero, o.zero_rows});
  prob.cones.push_back({ConeType::Nonnegative, o.nonneg_rows});
  for (int k = 0; k < o.soc_count; ++k) prob.cones.push_back({ConeType::SecondOrder, soc_dim(gen)});
  int m = 0;
  for (const Cone& c : prob.cones) m += c.dim;

  const int frows = o.p_factor_rows > 0 ? o.p_factor_rows : o.n / 2;
  std::vector<Eigen::Triplet<double>> tf;
  for (int r = 0; r < frows; ++r)
    for (int t = 0; t < 3; ++t) tf.emplace_back(r, col(r, frows), u(gen));
  const SparseMatrix F = detail_gen::from_triplets(frows, o.n, tf);
  SparseMatrix PtP = SparseMatrix(F.transpose()) * F;
  std::vector<Eigen::Triplet<double>> tp;
  for (int j = 0; j < o.n; ++j) {
    tp.emplace_back(j, j, 0.1);
    for (SparseMatrix::InnerIterator it(PtP, j); it; ++it)
      if (it.row() <= j) tp.emplace_back(it.row(), j, it.value());
  }
  prob.P = detail_gen::from_triplets(o.n, o.n, tp);

  std::vector<Eigen::Triplet<double>> ta;
  for (int i = 0; i < m; ++i) {
    for (int t = 0; t < o.per_row; ++t) ta.emplace_back(i, col(i, m), u(gen));
    if (i < o.zero_rows) ta.emplace_back(i, (i * 7) % o.n, 4.0);
  }
  prob.A = detail_gen::from_triplets(m, o.n, ta);
  detail_gen::finish_feasible(prob, gen);
  return prob;
}

struct StaircaseOptions {
  int nodes = 50;   ///< K discretisation nodes
  int states = 14;  ///< 6-DoF: mass, r, v, q, ω
  int inputs = 3;   ///< thrust vector
  unsigned seed = 1;
};

/// SCvx-shaped SOCP (Szmuk–Açıkmeşe structure, method.md §10): per node x_k, u_k, virtual
/// control ν_k, its ℓ₁ epigraph t_k and a trust-region radius η_k, plus the time dilation σ.
/// Rows: first-order-hold dynamics (dense A_k, B_k, C_k, S_k couple nodes k and k+1, zero
/// cone), boundary conditions, |ν| ≤ t (orthant), linearised thrust lower bound, and per node
/// six SOCs: thrust max (4), gimbal (4), glide slope (3), ω max (4), tilt (3) and the squared
/// trust region as ‖(2Δ, η−1)‖ ≤ η+1 (dim states+inputs+2). K = 50 gives 2,301 variables and
/// 300 cones. Numbers are random; only the pattern is the real one.
inline Problem staircase_socp(const StaircaseOptions& o) {
  std::mt19937 gen(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int K = o.nodes, nx = o.states, nu = o.inputs;
  const int per_node = nx + nu + nx + nx + 1;
  const int n = K * per_node + 1;
  auto X = [&](int k, int i) { return k * per_node + i; };
  auto U = [&](int k, int i) { return k * per_node + nx + i; };
  auto NU = [&](int k, int i) { return k * per_node + nx + nu + i; };
  auto T = [&](int k, int i) { return k * per_node + 2 * nx + nu + i; };
  auto ETA = [&](int k) { return k * per_node + 3 * nx + nu; };
  const int SIGMA = n - 1;

  Problem prob;
  std::vector<Eigen::Triplet<double>> ta;
  int row = 0;
  auto add_cone = [&](ConeType type, int dim) { prob.cones.push_back({type, dim}); };

  // Zero cone: initial state, dynamics k → k+1, final state (all but mass).
  const int zero_begin = row;
  for (int i = 0; i < nx; ++i) ta.emplace_back(row++, X(0, i), 1.0);
  for (int k = 0; k + 1 < K; ++k) {
    for (int i = 0; i < nx; ++i, ++row) {
      ta.emplace_back(row, X(k + 1, i), 1.0);
      for (int j = 0; j < nx; ++j)
        ta.emplace_back(row, X(k, j), (i == j ? -1.0 : 0.0) + 0.1 * u(gen));
      for (int j = 0; j < nu; ++j) {
        ta.emplace_back(row, U(k, j), 0.1 * u(gen));
        ta.emplace_back(row, U(k + 1, j), 0.1 * u(gen));
      }
      ta.emplace_back(row, SIGMA, 0.1 * u(gen));
      ta.emplace_back(row, NU(k, i), -1.0);
    }
  }
  for (int i = 1; i < nx; ++i) ta.emplace_back(row++, X(K - 1, i), 1.0);
  add_cone(ConeType::Zero, row - zero_begin);

  // Orthant: ±ν − t ≤ 0, −t_Tmin·u ≤ −T_min (linearised), σ ≥ σ_min.
  const int nn_begin = row;
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < nx; ++i) {
      ta.emplace_back(row, NU(k, i), 1.0);
      ta.emplace_back(row++, T(k, i), -1.0);
      ta.emplace_back(row, NU(k, i), -1.0);
      ta.emplace_back(row++, T(k, i), -1.0);
    }
    for (int j = 0; j < nu; ++j) ta.emplace_back(row, U(k, j), -u(gen));
    ++row;
  }
  ta.emplace_back(row++, SIGMA, -1.0);
  add_cone(ConeType::Nonnegative, row - nn_begin);

  // SOCs per node. Row s = b − A x ∈ K, so "−coefficient" puts the variable into s.
  for (int k = 0; k < K; ++k) {
    // thrust max: (T_max, u)
    ++row;
    for (int j = 0; j < nu; ++j) ta.emplace_back(row++, U(k, j), -1.0);
    add_cone(ConeType::SecondOrder, nu + 1);
    // gimbal: (u_z / cos γ, u)
    ta.emplace_back(row++, U(k, nu - 1), -1.064);
    for (int j = 0; j < nu; ++j) ta.emplace_back(row++, U(k, j), -1.0);
    add_cone(ConeType::SecondOrder, nu + 1);
    // glide slope: (tan·r_z, r_x, r_y) on state entries 1..3
    ta.emplace_back(row++, X(k, 3), -2.75);
    ta.emplace_back(row++, X(k, 1), -1.0);
    ta.emplace_back(row++, X(k, 2), -1.0);
    add_cone(ConeType::SecondOrder, 3);
    // ω max: (ω_max, ω) on the last three states
    ++row;
    for (int j = 0; j < 3; ++j) ta.emplace_back(row++, X(k, nx - 3 + j), -1.0);
    add_cone(ConeType::SecondOrder, 4);
    // tilt: (c, q_x, q_y) on quaternion entries
    ++row;
    ta.emplace_back(row++, X(k, 8), -1.0);
    ta.emplace_back(row++, X(k, 9), -1.0);
    add_cone(ConeType::SecondOrder, 3);
    // trust region: ‖(2(x−x̄), 2(u−ū), η−1)‖ ≤ η+1
    ta.emplace_back(row++, ETA(k), -1.0);
    for (int i = 0; i < nx; ++i) ta.emplace_back(row++, X(k, i), -2.0);
    for (int j = 0; j < nu; ++j) ta.emplace_back(row++, U(k, j), -2.0);
    ta.emplace_back(row++, ETA(k), -1.0);
    add_cone(ConeType::SecondOrder, nx + nu + 2);
  }
  const int m = row;
  prob.A = detail_gen::from_triplets(m, n, ta);

  // Small quadratic on the inputs (energy-like), so P is sparse PSD and singular.
  std::vector<Eigen::Triplet<double>> tp;
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < nu; ++j) tp.emplace_back(U(k, j), U(k, j), 0.01);
  prob.P = detail_gen::from_triplets(n, n, tp);
  detail_gen::finish_feasible(prob, gen);
  return prob;
}

}  // namespace hoclbf::conic::testing
