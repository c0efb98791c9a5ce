// Per-iteration cost of the sparse KKT backend on an SCvx-shaped SOCP (K nodes; K = 50 is
// the ~2,300-variable, 300-cone problem of docs/reference-values.md), and a whole solve.
//
//   build/bench/conic_sparse/bench_conic_sparse --benchmark_filter=Staircase
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "kkt_sparse.hpp"
#include "kkt_test_support.hpp"
#include "random_conic_problems.hpp"

namespace {

using namespace hoclbf::conic;
using hoclbf::conic::detail::KktSettings;
using hoclbf::conic::detail::KktStatus;
using hoclbf::conic::detail::SparseKkt;

struct StaircaseKkt {
  Problem prob;
  detail::ConeLayout layout;
  hoclbf::conic::testing::Scaling scaling;
  SparseKkt kkt;

  explicit StaircaseKkt(int nodes, KktSettings settings = {}) {
    prob = hoclbf::conic::testing::staircase_socp({.nodes = nodes});
    layout = hoclbf::conic::testing::make_layout(prob.cones);
    std::mt19937 gen(7);
    scaling = hoclbf::conic::testing::random_scaling(layout, 2.0, gen);
    if (kkt.setup(prob.P, prob.A, layout, settings) != KktStatus::Ok) std::abort();
    if (kkt.update_scaling(scaling.view()) != KktStatus::Ok) std::abort();
  }

  void label(benchmark::State& state) const {
    const int n = static_cast<int>(prob.A.cols()), m = static_cast<int>(prob.A.rows());
    state.counters["n"] = n;
    state.counters["m"] = m;
    state.counters["cones"] = static_cast<double>(prob.cones.size());
    state.counters["nnzL"] = kkt.ldl().nonzeros_L();
  }
};

void BM_SparseKktFactor_Staircase(benchmark::State& state) {
  StaircaseKkt s(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    s.kkt.update_scaling(s.scaling.view());
    if (s.kkt.factor() != KktStatus::Ok) state.SkipWithError("factor failed");
  }
  s.label(state);
}
BENCHMARK(BM_SparseKktFactor_Staircase)->Arg(15)->Arg(50)->Unit(benchmark::kMicrosecond);

void BM_SparseKktSolveRefined_Staircase(benchmark::State& state) {
  StaircaseKkt s(static_cast<int>(state.range(0)));
  s.kkt.factor();
  const int n = static_cast<int>(s.prob.A.cols()), m = static_cast<int>(s.prob.A.rows());
  std::vector<double> rx(n, 1.0), rz(m, -1.0), dx(n), dz(m);
  for (auto _ : state) {
    if (s.kkt.solve(rx, rz, dx, dz) != KktStatus::Ok) state.SkipWithError("solve failed");
  }
  s.label(state);
  state.counters["refine"] = s.kkt.refinement_steps();
}
BENCHMARK(BM_SparseKktSolveRefined_Staircase)->Arg(15)->Arg(50)->Unit(benchmark::kMicrosecond);

// One forward/backward substitution, no refinement: the unit a refined solve repeats.
void BM_SparseKktSolveUnrefined_Staircase(benchmark::State& state) {
  KktSettings settings;
  settings.iterative_refinement = false;
  StaircaseKkt s(static_cast<int>(state.range(0)), settings);
  s.kkt.factor();
  const int n = static_cast<int>(s.prob.A.cols()), m = static_cast<int>(s.prob.A.rows());
  std::vector<double> rx(n, 1.0), rz(m, -1.0), dx(n), dz(m);
  for (auto _ : state) {
    if (s.kkt.solve(rx, rz, dx, dz) != KktStatus::Ok) state.SkipWithError("solve failed");
  }
  s.label(state);
}
BENCHMARK(BM_SparseKktSolveUnrefined_Staircase)->Arg(15)->Arg(50)->Unit(benchmark::kMicrosecond);

void BM_SparseSolver_Staircase(benchmark::State& state) {
  const Problem prob = hoclbf::conic::testing::staircase_socp({.nodes = int(state.range(0))});
  Settings settings;
  settings.backend = Backend::Sparse;
  Solver solver;
  solver.setup(prob, settings);
  int iterations = 0;
  for (auto _ : state) {
    const Result& r = solver.solve();
    if (!is_solved(r.status)) state.SkipWithError("not solved");
    iterations = r.iterations;
  }
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_SparseSolver_Staircase)->Arg(15)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
