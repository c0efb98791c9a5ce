// Rocket HOCLBF speed (docs/rocket.md §6). BM_RocketStep records the states of a whole
// landing of a scenario (one run of its closed loop), then replays them through the
// scenario's controller, timing each step (guidance + automatic derivatives + program update
// + solve); counters report median, p99 and max per step in µs. BM_RocketLanding times a whole
// closed-loop landing (setup + run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/controller_law.hpp"

namespace {

using namespace hoclbf;

io::Scenario load(const std::string& name) {
  return io::load_scenario(std::string(HOCLBF_SCENARIO_DIR) + "/" + name);
}

void BM_RocketStep(benchmark::State& state, const char* file) {
  io::Scenario sc = load(file);
  std::vector<double> time;
  std::vector<Eigen::VectorXd> xs;
  {
    sim::ClosedLoop loop;
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
    const sim::RunSummary sum = loop.run();
    if (sum.outcome != sim::Outcome::Landed) {
      state.SkipWithError(("the recorded run did not land: " + sum.reason).c_str());
      return;
    }
    const sim::RunLog& log = loop.log();
    for (Eigen::Index k = 0; k < log.rows; ++k) {
      time.push_back(log.time(k));
      xs.emplace_back(log.state.col(k));
    }
  }
  control::Controller& ctrl = dynamic_cast<sim::ControllerLaw&>(*sc.parts.law).controller();
  std::vector<double> us, solver_us, iters;
  us.reserve(1 << 20);
  solver_us.reserve(1 << 20);
  iters.reserve(1 << 20);
  std::size_t k = xs.size();
  for (auto _ : state) {
    if (k == xs.size()) {
      k = 0;
      ctrl.reset(sc.x0);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const control::StepResult& r = ctrl.step(time[k], xs[k]);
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
    // The split shows how much of a step is the conic solve and how much guidance,
    // derivatives and the program update.
    std::sort(solver_us.begin(), solver_us.end());
    state.counters["solve_median_us"] = solver_us[solver_us.size() / 2];
    double iter_sum = 0.0;
    for (double i : iters) iter_sum += i;
    state.counters["iter_mean"] = iter_sum / static_cast<double>(iters.size());
  }
  state.counters["steps_per_landing"] = static_cast<double>(xs.size());
}

void BM_RocketLanding(benchmark::State& state, const char* file) {
  io::Scenario sc = load(file);
  for (auto _ : state) {
    sim::ClosedLoop loop;
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
    const sim::RunSummary sum = loop.run();
    benchmark::DoNotOptimize(sum.final_time);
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
