// Rocket HOCLBF speed (docs/rocket.md §6). BM_RocketStep replays the states of a whole
// landing of a scenario through the controller, timing each step (guidance + automatic
// derivatives + program update + solve); counters report median, p99 and max per step in µs.
// BM_RocketLanding times a whole closed-loop landing.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "rocket_landing_harness.hpp"

namespace {

using namespace hoclbf;

io::RocketScenario load(const std::string& name) {
  return io::load_rocket_scenario(std::string(HOCLBF_SCENARIO_DIR) + "/" + name);
}

rocket_test::LandingSimSettings sim_settings(const io::RocketScenario& sc, bool log) {
  rocket_test::LandingSimSettings s;
  s.dt = sc.dt;
  s.t_max = sc.t_max;
  s.rk4_substeps = sc.rk4_substeps;
  s.stop_epsilon = sc.stop_epsilon;
  s.log = log;
  return s;
}

void BM_RocketStep(benchmark::State& state, const char* file) {
  const io::RocketScenario sc = load(file);
  models::RocketController ctrl(sc.settings, sc.x0);
  const rocket_test::LandingRun run =
      rocket_test::simulate_landing(ctrl, sc.x0, sim_settings(sc, true));
  std::vector<Eigen::VectorXd> xs;
  for (const auto& x : run.states) xs.emplace_back(x);
  std::vector<double> us, solver_us, iters;
  us.reserve(1 << 20);
  solver_us.reserve(1 << 20);
  iters.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == xs.size()) {
      k = 0;
      ctrl.reset(sc.x0);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const control::StepResult& r = ctrl.step(run.time[k], xs[k]);
    benchmark::DoNotOptimize(r.u.data());
    const auto t1 = std::chrono::steady_clock::now();
    if (us.size() < us.capacity()) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      solver_us.push_back(r.solve_time_s * 1e6);
      iters.push_back(r.iterations);
    }
    ++k;
  }
  std::sort(us.begin(), us.end());
  if (!us.empty()) {
    state.counters["median_us"] = us[us.size() / 2];
    state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
    state.counters["max_us"] = us.back();
    // The split shows how much of a step is the conic solve (issue 2's target) and how much
    // guidance, derivatives and the program update.
    std::sort(solver_us.begin(), solver_us.end());
    state.counters["solve_median_us"] = solver_us[solver_us.size() / 2];
    double iter_sum = 0.0;
    for (double i : iters) iter_sum += i;
    state.counters["iter_mean"] = iter_sum / static_cast<double>(iters.size());
  }
  state.counters["steps_per_landing"] = static_cast<double>(xs.size());
}

void BM_RocketLanding(benchmark::State& state, const char* file) {
  const io::RocketScenario sc = load(file);
  models::RocketController ctrl(sc.settings, sc.x0);
  const auto s = sim_settings(sc, false);
  for (auto _ : state) {
    const rocket_test::LandingRun run = rocket_test::simulate_landing(ctrl, sc.x0, s);
    benchmark::DoNotOptimize(run.t_final);
  }
}

BENCHMARK_CAPTURE(BM_RocketStep, high_velocity_60deg, "rocket_high_velocity_60deg.toml")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_RocketStep, glide_slope_45deg, "rocket_glide_slope_45deg.toml")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_RocketStep, szmuk_70deg, "rocket_szmuk_70deg.toml")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_RocketLanding, high_velocity_60deg, "rocket_high_velocity_60deg.toml")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
