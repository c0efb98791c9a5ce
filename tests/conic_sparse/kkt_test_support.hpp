// Helpers for driving a KktSolver (src/conic/kkt.hpp) directly: the cone layout the IPM
// would build, and a random Nesterov–Todd-shaped scaling for it.
//
//   ConeLayout L = make_layout(problem.cones);
//   Scaling s = random_scaling(L, 2.0, gen);     // h, η², w̄, dense H_k
//   kkt.update_scaling(s.view());
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "kkt.hpp"

namespace hoclbf::conic::testing {

using detail::ConeLayout;
using detail::ConeScaling;

inline ConeLayout make_layout(const std::vector<Cone>& cones) {
  ConeLayout L;
  L.cones = cones;
  int row = 0, w = 0, dense = 0;
  for (const Cone& c : cones) {
    L.offsets.push_back(row);
    if (c.type == ConeType::Zero) L.num_zero_rows += c.dim;
    if (c.type == ConeType::Nonnegative) L.num_nonneg_rows += c.dim;
    if (c.type == ConeType::SecondOrder) {
      ++L.num_soc;
      L.soc_row.push_back(row);
      L.soc_dim.push_back(c.dim);
      L.soc_w_offset.push_back(w);
      L.soc_dense_offset.push_back(dense);
      w += c.dim;
      dense += c.dim * c.dim;
    }
    row += c.dim;
  }
  L.m = row;
  L.soc_w_size = w;
  L.soc_dense_size = dense;
  return L;
}

// Nesterov–Todd-shaped scaling: h > 0 on orthant rows; H_k = η²(2w̄w̄ᵀ − J), w̄ᵀJw̄ = 1.
struct Scaling {
  std::vector<double> h, eta2, w, H;
  ConeScaling view() const { return ConeScaling{h, eta2, w, H}; }
};

inline Scaling random_scaling(const ConeLayout& L, double spread, std::mt19937& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> logh(-spread, spread);
  Scaling s;
  s.h.assign(L.m, 0.0);
  for (std::size_t c = 0; c < L.cones.size(); ++c) {
    if (L.cones[c].type != ConeType::Nonnegative) continue;
    for (int i = 0; i < L.cones[c].dim; ++i) s.h[L.offsets[c] + i] = std::pow(10.0, logh(gen));
  }
  s.eta2.resize(L.num_soc);
  s.w.resize(L.soc_w_size);
  s.H.resize(L.soc_dense_size);
  for (int k = 0; k < L.num_soc; ++k) {
    const int d = L.soc_dim[k];
    double* w = s.w.data() + L.soc_w_offset[k];
    double sq = 0.0;
    for (int i = 1; i < d; ++i) {
      w[i] = 2.0 * u(gen);
      sq += w[i] * w[i];
    }
    w[0] = std::sqrt(1.0 + sq);
    s.eta2[k] = std::pow(10.0, logh(gen));
    double* H = s.H.data() + L.soc_dense_offset[k];
    for (int b = 0; b < d; ++b) {
      for (int a = 0; a < d; ++a) {
        const double J = (a == b) ? (a == 0 ? 1.0 : -1.0) : 0.0;
        H[a + b * d] = s.eta2[k] * (2.0 * w[a] * w[b] - J);
      }
    }
  }
  return s;
}

}  // namespace hoclbf::conic::testing
