// SCvx benchmarks (docs/scvx.md §7): the whole solve of the Szmuk case (setup excluded,
// done once), with counters for iterations and the per-iteration split discretisation vs
// SOCP; and the two parts alone.
//
//   build/bench/scvx/bench_scvx --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <string>

#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;

void report(benchmark::State& state, const Result& r) {
  const double it = r.iterations > 0 ? r.iterations : 1;
  state.counters["iterations"] = r.iterations;
  state.counters["converged"] = r.status == Status::Converged ? 1 : 0;
  state.counters["t_f"] = r.sigma;
  state.counters["socp_ms_per_it"] = 1e3 * r.socp_time_s / it;
  state.counters["disc_ms_per_it"] = 1e3 * r.discretisation_time_s / it;
  state.counters["total_ms"] = 1e3 * r.total_time_s;
  int ipm = 0;
  for (const auto& h : r.history) ipm += h.socp_iterations;
  state.counters["ipm_it_per_socp"] = ipm / it;
}

// Solves the Szmuk case with settings s once per benchmark iteration and reports the last result.
const Result& solve_szmuk(benchmark::State& state, const Settings& s, Solver& solver) {
  solver.setup(szmuk_case(), s);
  for (auto _ : state) {
    const Result& r = solver.solve();
    benchmark::DoNotOptimize(r.sigma);
  }
  report(state, solver.result());
  return solver.result();
}

void BM_ScvxSolve(benchmark::State& state) {
  Settings s;
  s.K = static_cast<int>(state.range(0));
  Solver solver;
  state.counters["setup_ms"] = 1e3 * solve_szmuk(state, s, solver).setup_time_s;
}
BENCHMARK(BM_ScvxSolve)->Arg(50)->Arg(15)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The ratio-test trust regions (docs/scvx.md §3.1) with the settings of
// scenarios/scvx_szmuk_adaptive{,_radius}.toml.
void BM_ScvxSolveAdaptive(benchmark::State& state) {
  Settings s;
  s.K = 50;
  s.trust_region = state.range(0) == 0 ? TrustRegion::Adaptive : TrustRegion::AdaptiveRadius;
  s.max_iterations = 40;
  s.delta_tol = 1e-4;
  Solver solver;
  state.counters["rejected"] = solve_szmuk(state, s, solver).rejected_steps;
  state.SetLabel(std::string(to_string(s.trust_region)));
}
BENCHMARK(BM_ScvxSolveAdaptive)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same with the SOCPs solved to 1e-6 instead of the solver's 1e-8 default.
void BM_ScvxSolveLooseSocp(benchmark::State& state) {
  Settings s;
  s.K = static_cast<int>(state.range(0));
  s.socp.tol_gap_abs = s.socp.tol_gap_rel = s.socp.tol_feas = 1e-6;
  Solver solver;
  solve_szmuk(state, s, solver);
}
BENCHMARK(BM_ScvxSolveLooseSocp)->Arg(50)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_ScvxDiscretisation(benchmark::State& state) {
  const int K = static_cast<int>(state.range(0));
  Settings s;
  s.K = K;
  Solver solver;
  solver.setup(szmuk_case(), s);
  Eigen::MatrixXd X, U;
  double sigma = 0.0;
  solver.initial_guess(X, U, sigma);
  Discretization disc(hoclbf::models::Rocket6DoF{}, K, s.rk4_substeps, s.velocity_frame);
  for (auto _ : state) benchmark::DoNotOptimize(disc.compute(X, U, sigma));
}
BENCHMARK(BM_ScvxDiscretisation)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
