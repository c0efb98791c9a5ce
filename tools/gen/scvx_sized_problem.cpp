#include "scvx_sized_problem.hpp"

#include <Eigen/SparseCore>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <vector>

namespace hoclbf::gen {

conic::Problem scvx_sized_problem() {
  const int K = 50, nx = 14, nu = 3;
  // variables per node: x(14), u(3), σ(1), ν(14), t_ν(14) = 46 → 2,300.
  const int per = nx + nu + 1 + nx + nx;
  const int n = K * per;
  auto X = [&](int k, int i) { return k * per + i; };
  auto U = [&](int k, int i) { return k * per + nx + i; };
  auto S = [&](int k) { return k * per + nx + nu; };
  auto V = [&](int k, int i) { return k * per + nx + nu + 1 + i; };
  auto Tn = [&](int k, int i) { return k * per + nx + nu + 1 + nx + i; };
  std::vector<Eigen::Triplet<double>> A;
  std::vector<double> b;
  int row = 0;
  std::uint64_t st = 42;
  auto rnd = [&]() {
    st = st * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(st >> 11) * 0x1.0p-53 - 0.5;
  };
  // Zero cone: x0 fixed, dynamics x_{k+1} = A_k x_k + B_k u_k + ν_k (sparse A_k).
  for (int i = 0; i < nx; ++i, ++row) {
    A.emplace_back(row, X(0, i), 1.0);
    b.push_back(0.01 * (i + 1));
  }
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < nx; ++i, ++row) {
      A.emplace_back(row, X(k + 1, i), 1.0);
      A.emplace_back(row, X(k, i), -1.0);
      A.emplace_back(row, X(k, (i + 1) % nx), -0.05 * (1.0 + rnd()));
      A.emplace_back(row, U(k, i % nu), -0.1 * (1.0 + rnd()));
      A.emplace_back(row, V(k, i), -1.0);
      b.push_back(0.01 * rnd());
    }
  const int n_zero = row;
  // Nonnegative: |ν| ≤ t_ν (two rows each), σ ≤ σ_max.
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < nx; ++i) {
      A.emplace_back(row, V(k, i), 1.0);
      A.emplace_back(row, Tn(k, i), -1.0);
      b.push_back(0.0);
      ++row;
      A.emplace_back(row, V(k, i), -1.0);
      A.emplace_back(row, Tn(k, i), -1.0);
      b.push_back(0.0);
      ++row;
    }
    A.emplace_back(row, S(k), 1.0);
    b.push_back(5.0);
    ++row;
  }
  const int n_nonneg = row - n_zero;
  std::vector<conic::Cone> cones = {{conic::ConeType::Zero, n_zero},
                                    {conic::ConeType::Nonnegative, n_nonneg}};
  // One SOC block as rows s = b − A x: the head row (A entry head_a at head_col, none when
  // head_col < 0; b = head_b), then a row −coef·x_j (b = 0) per tail variable j.
  const auto soc_block = [&](int head_col, double head_a, double head_b,
                             std::initializer_list<int> tail, double coef) {
    if (head_col >= 0) A.emplace_back(row, head_col, head_a);
    b.push_back(head_b);
    ++row;
    for (const int j : tail) {
      A.emplace_back(row, j, -coef);
      b.push_back(0.0);
      ++row;
    }
    cones.push_back({conic::ConeType::SecondOrder, 1 + static_cast<int>(tail.size())});
  };
  const double cg = std::cos(20.0 * 3.14159265358979 / 180.0);
  for (int k = 0; k < K; ++k) {
    const std::initializer_list<int> u = {U(k, 0), U(k, 1), U(k, 2)};
    soc_block(S(k), -1.0, 0.0, u, 1.0);                      // ‖u‖ ≤ σ
    soc_block(U(k, 2), -1.0, 0.1, u, cg);                    // cos δ ‖u‖ ≤ u_z + 0.1
    soc_block(X(k, 2), -1.0, 2.0, {X(k, 0), X(k, 1)}, 1.0);  // glide slope ‖(x0, x1)‖ ≤ x2 + 2
    soc_block(X(k, 13), 0.0 + 1e-3, 1.0, {X(k, 10), X(k, 11), X(k, 12)}, 1.0);  // rate ≤ 1
    soc_block(-1, 0.0, 3.0, {X(k, 3), X(k, 4), X(k, 5)}, 1.0);                  // speed ≤ 3
    soc_block(-1, 0.0, 3.0, {X(k, 6), X(k, 7), X(k, 8), X(k, 9)}, 1.0);         // attitude ≤ 3
  }
  conic::Problem p;
  p.A.resize(row, n);
  p.A.setFromTriplets(A.begin(), A.end());
  p.A.makeCompressed();
  p.b = Eigen::Map<Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  // Objective: σ (fuel), 1e3·Σ t_ν, small trust-region quadratic on x and u.
  std::vector<Eigen::Triplet<double>> P;
  p.q = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < K; ++k) {
    p.q[S(k)] = 1.0;
    for (int i = 0; i < nx; ++i) {
      p.q[Tn(k, i)] = 1e3;
      P.emplace_back(X(k, i), X(k, i), 1e-3);
    }
    for (int i = 0; i < nu; ++i) P.emplace_back(U(k, i), U(k, i), 1e-3);
  }
  p.P.resize(n, n);
  p.P.setFromTriplets(P.begin(), P.end());
  p.P.makeCompressed();
  p.cones = std::move(cones);
  return p;
}

}  // namespace hoclbf::gen
