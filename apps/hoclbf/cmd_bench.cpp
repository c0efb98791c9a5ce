// `hoclbf bench [SCENARIO...] [--repeat N]`: per-step time of whole closed-loop runs
// (controller step = derivatives + program update + solve), median / p99 / max over every
// step of N repeated runs of each scenario.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace {

int bench(std::vector<std::string> files, int repeat) {
  using namespace hoclbf;
  if (files.empty()) {
    // Default: every scenario of the repository's scenarios/ folder (run from the root).
    const std::filesystem::path dir = "scenarios";
    if (!std::filesystem::is_directory(dir))
      throw std::runtime_error("no scenario given and no ./scenarios folder to bench");
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".toml") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  }
  std::printf("%-32s %8s %6s %12s %10s %10s %10s\n", "scenario", "steps", "runs", "outcome",
              "median_us", "p99_us", "max_us");
  int errors = 0;
  for (const auto& f : files) {
    try {
      io::Scenario sc = io::load_scenario(f);
      Eigen::VectorXd all;
      Eigen::Index total = 0;
      sim::RunSummary last;
      for (int r = 0; r < repeat; ++r) {
        sim::ClosedLoop loop;
        loop.setup(sc.parts.view(), sc.loop, sc.x0);
        last = loop.run();
        const auto& log = loop.log();
        all.conservativeResize(total + log.rows);
        all.segment(total, log.rows) = log.step_us.head(log.rows);
        total += log.rows;
      }
      const sim::StepTimeStats st = sim::step_time_stats(all, total);
      std::printf("%-32s %8ld %6d %12s %10.2f %10.2f %10.2f\n", sc.name.c_str(),
                  static_cast<long>(last.steps), repeat,
                  std::string(sim::to_string(last.outcome)).c_str(), st.median_us, st.p99_us,
                  st.max_us);
    } catch (const std::exception& e) {
      // One bad file does not hide the others' figures; the exit code still reports it.
      std::fflush(stdout);
      std::fprintf(stderr, "hoclbf bench: %s\n", e.what());
      ++errors;
    }
    std::fflush(stdout);
  }
  return errors == 0 ? 0 : 1;
}

const hoclbf::app::CommandRegistrar registrar{
    "bench", "Per-step time (derivatives + update + solve) of whole scenario runs",
    [](CLI::App& sub) {
      auto files = std::make_shared<std::vector<std::string>>();
      auto repeat = std::make_shared<int>(5);
      sub.add_option("scenarios", *files, "Scenario files (default: scenarios/*.toml)");
      sub.add_option("--repeat", *repeat, "Runs per scenario")->check(CLI::PositiveNumber);
      return [files, repeat]() { return bench(*files, *repeat); };
    }};

}  // namespace
