// Google Benchmark of hoclbf::conic.
//   BM_ControlStep: 10,000 random control-step instances (tools/gen/control_step_problem),
//     solved through the update path of one Solver at the default 1e-8 tolerances; reports
//     the median and p99 solve time per instance (µs), iterations mean/max and % solved.
//   BM_ScvxSized: one SCvx-sized SOCP (≈2,300 variables, ≈300 cones), Automatic backend.
// Run: build/bench/conic/bench_conic --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "control_step_problem.hpp"
#include "control_step_timing.hpp"
#include "hoclbf/conic/solver.hpp"

namespace {

using hoclbf::conic::Problem;
using hoclbf::conic::Solver;
using hoclbf::conic::Status;

constexpr int kInstances = 10000;

using hoclbf::bench::percentile;
using hoclbf::bench::update_and_solve;

const std::vector<Problem>& control_step_instances() {
  static const std::vector<Problem> instances = [] {
    std::vector<Problem> v;
    v.reserve(kInstances);
    for (int i = 0; i < kInstances; ++i) v.push_back(hoclbf::gen::control_step_problem(i).problem);
    return v;
  }();
  return instances;
}

// One benchmark iteration = update + solve of all 10,000 instances; each solve timed alone.
void BM_ControlStep(benchmark::State& state) {
  const auto& inst = control_step_instances();
  Solver solver;
  solver.setup(inst[0]);
  // Per instance, the fastest of the benchmark iterations: filters preemption on a shared
  // machine (each sweep is one benchmark iteration).
  std::vector<double> times(inst.size(), std::numeric_limits<double>::infinity());
  double iter_sum = 0.0, iter_max = 0.0, solved = 0.0, total = 0.0;
  for (auto _ : state) {
    double batch = 0.0;
    for (std::size_t k = 0; k < inst.size(); ++k) {
      double us = 0.0;
      const auto& r = update_and_solve(solver, inst[k], us);
      benchmark::DoNotOptimize(r.x.data());
      times[k] = std::min(times[k], us);
      batch += us;
      iter_sum += r.iterations;
      iter_max = std::max(iter_max, static_cast<double>(r.iterations));
      solved += r.status == Status::Solved ? 1.0 : 0.0;
      total += 1.0;
    }
    state.SetIterationTime(batch * 1e-6);
  }
  state.counters["median_us"] = percentile(times, 0.5);
  state.counters["p99_us"] = percentile(times, 0.99);
  state.counters["max_us"] = percentile(times, 1.0);
  state.counters["iter_mean"] = iter_sum / total;
  state.counters["iter_max"] = iter_max;
  state.counters["solved_pct"] = 100.0 * solved / total;
  state.counters["instances"] = static_cast<double>(inst.size());
}
BENCHMARK(BM_ControlStep)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

// SCvx-like sparse SOCP: K nodes of a discretised double integrator with 14 states and 3
// inputs, virtual controls ν with an ℓ₁ penalty (epigraph rows), a trust-region penalty, and
// per node: ‖T‖ ≤ σ_k (SOC 4), gimbal cos δ‖T‖ ≤ T_z (SOC 4), glide slope (SOC 3), rate SOC,
// speed ‖v‖ ≤ 3 (SOC 4) and an attitude bound (SOC 5). Sizes are chosen to land near 2,300
// variables and 300 cones. The initial state lies inside every cone and the virtual controls
// keep the dynamics satisfiable, so the program is feasible; the counters report how the
// solve ended (docs/conic.md §Known limitations: the sparse backend stops at reduced accuracy
// on it, the dense one solves it).
Problem scvx_sized_problem() {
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
  std::vector<hoclbf::conic::Cone> cones = {{hoclbf::conic::ConeType::Zero, n_zero},
                                            {hoclbf::conic::ConeType::Nonnegative, n_nonneg}};
  const double cg = std::cos(20.0 * 3.14159265358979 / 180.0);
  for (int k = 0; k < K; ++k) {
    // ‖u‖ ≤ σ
    A.emplace_back(row, S(k), -1.0);
    b.push_back(0.0);
    ++row;
    for (int i = 0; i < nu; ++i, ++row) {
      A.emplace_back(row, U(k, i), -1.0);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 4});
    // cos δ ‖u‖ ≤ u_z + 0.1
    A.emplace_back(row, U(k, 2), -1.0);
    b.push_back(0.1);
    ++row;
    for (int i = 0; i < nu; ++i, ++row) {
      A.emplace_back(row, U(k, i), -cg);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 4});
    // glide slope ‖(x0, x1)‖ ≤ x2 + 2
    A.emplace_back(row, X(k, 2), -1.0);
    b.push_back(2.0);
    ++row;
    for (int i = 0; i < 2; ++i, ++row) {
      A.emplace_back(row, X(k, i), -1.0);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 3});
    // rate ‖(x10, x11, x12)‖ ≤ 1
    A.emplace_back(row, X(k, 13), 0.0 + 1e-3);
    b.push_back(1.0);
    ++row;
    for (int i = 10; i < 13; ++i, ++row) {
      A.emplace_back(row, X(k, i), -1.0);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 4});
    // speed ‖(x3, x4, x5)‖ ≤ 3
    b.push_back(3.0);
    ++row;
    for (int i = 3; i < 6; ++i, ++row) {
      A.emplace_back(row, X(k, i), -1.0);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 4});
    // attitude ‖(x6, x7, x8, x9)‖ ≤ 3
    b.push_back(3.0);
    ++row;
    for (int i = 6; i < 10; ++i, ++row) {
      A.emplace_back(row, X(k, i), -1.0);
      b.push_back(0.0);
    }
    cones.push_back({hoclbf::conic::ConeType::SecondOrder, 5});
  }
  Problem p;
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

void BM_ScvxSized(benchmark::State& state) {
  const Problem p = scvx_sized_problem();
  Solver solver;
  solver.setup(p);
  Status status = Status::Unsolved;
  int iters = 0;
  for (auto _ : state) {
    const auto& r = solver.solve();
    status = r.status;
    iters = r.iterations;
    benchmark::DoNotOptimize(r.x.data());
  }
  state.counters["n"] = static_cast<double>(p.q.size());
  state.counters["m"] = static_cast<double>(p.b.size());
  state.counters["cones"] = static_cast<double>(p.cones.size());
  state.counters["iterations"] = iters;
  state.counters["solved"] = status == Status::Solved ? 1.0 : 0.0;
  state.counters["sparse_backend"] =
      solver.result().backend_used == hoclbf::conic::Backend::Sparse ? 1.0 : 0.0;
  state.counters["almost_solved"] = status == Status::AlmostSolved ? 1.0 : 0.0;
}
BENCHMARK(BM_ScvxSized)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
