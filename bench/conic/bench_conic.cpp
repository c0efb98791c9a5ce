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
#include "scvx_sized_problem.hpp"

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

void BM_ScvxSized(benchmark::State& state) {
  const Problem p = hoclbf::gen::scvx_sized_problem();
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
