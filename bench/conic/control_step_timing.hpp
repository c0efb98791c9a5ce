// What bench_conic (BM_ControlStep) and control_step_sweep share, so that both time the same
// thing the same way: one update_* + solve() of a control-step instance through the update path,
// and the percentile of the per-instance times.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <vector>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::bench {

inline std::span<const double> values(const conic::SparseMatrix& M) {
  return {M.valuePtr(), static_cast<std::size_t>(M.nonZeros())};
}
inline std::span<const double> values(const Eigen::VectorXd& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

/// p's values into the solver (same pattern as at setup), then solve(); the wall time of both
/// in µs goes to `us`.
inline const conic::Result& update_and_solve(conic::Solver& solver, const conic::Problem& p,
                                             double& us) {
  const auto t0 = std::chrono::steady_clock::now();
  solver.update_P(values(p.P));
  solver.update_q(values(p.q));
  solver.update_A(values(p.A));
  solver.update_b(values(p.b));
  const conic::Result& r = solver.solve();
  const auto t1 = std::chrono::steady_clock::now();
  us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  return r;
}

/// The p-quantile (0 ≤ p ≤ 1) of v, linearly interpolated between order statistics.
inline double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace hoclbf::bench
