// `hoclbf sweep [--out DIR] [--p1 a:b:n] [--p2 a:b:n] [SCENARIO]`: the feasibility map of the
// base CLF-CBF rocket controller over a grid of FIXED glide-slope class-K coefficients
// (p̃₁, p̃₂) (docs/method.md §3; docs/rocket.md §7). Each cell is the scenario file's
// settings (read once: io::RocketModelSettings) with the base controller and the glide
// slope's fixed p̃ = (p̃₁, p̃₂), rebuilt (io::rebuild) and run through the same closed loop as
// `hoclbf run`; per cell: feasible at every control step? landed?
// → DIR/feasibility_map.csv (plotted by tools/plot/plot_rocket.py).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "hoclbf/io/run_output.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace {

// Each cell is a whole closed-loop run (about a second for the rocket): 10,000 cells are hours
// of work, more is a typo (1:1:1000000).
constexpr long kMaxSweepCells = 10000;

struct Grid {
  double lo = 0.0, hi = 0.0;
  int n = 1;
  double at(int i) const { return n == 1 ? lo : lo + (hi - lo) * i / (n - 1); }
};

// "a:b:n" → n points from a to b inclusive (n ≥ 1; n = 1 needs a = b), a, b > 0.
Grid parse_grid(const std::string& text, const char* option) {
  Grid g;
  const auto c1 = text.find(':');
  const auto c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
  const std::string bad = std::string("--") + option + " must be a:b:n with 0 < a <= b, n >= 1 ";
  if (c2 == std::string::npos) throw std::runtime_error(bad + "(got \"" + text + "\")");
  try {
    std::size_t used = 0;
    g.lo = std::stod(text.substr(0, c1), &used);
    g.hi = std::stod(text.substr(c1 + 1, c2 - c1 - 1));
    g.n = std::stoi(text.substr(c2 + 1));
  } catch (const std::exception&) {
    throw std::runtime_error(bad + "(got \"" + text + "\")");
  }
  if (!(g.lo > 0.0) || !(g.hi >= g.lo) || !std::isfinite(g.hi) || g.n < 1 ||
      (g.n == 1 && g.hi != g.lo))
    throw std::runtime_error(bad + "(got \"" + text + "\")");
  return g;
}

std::string fmt(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

int sweep(const std::string& file, const std::string& out_dir, const std::string& p1s,
          const std::string& p2s, bool quiet) {
  using namespace hoclbf;
  io::register_rocket6dof_model();
  const Grid g1 = parse_grid(p1s, "p1"), g2 = parse_grid(p2s, "p2");
  if (static_cast<long>(g1.n) * g2.n > kMaxSweepCells)
    throw std::runtime_error(
        "--p1 and --p2 ask for " + std::to_string(g1.n) + " x " + std::to_string(g2.n) + " = " +
        std::to_string(static_cast<long>(g1.n) * g2.n) + " cells, more than the " +
        std::to_string(kMaxSweepCells) + " a sweep may have");
  // Read the file once; each cell changes the settings struct and rebuilds the parts.
  io::Scenario sc = io::load_scenario(file);
  auto* settings = std::any_cast<io::RocketModelSettings>(&sc.model_settings);
  if (sc.model != "rocket6dof" || settings == nullptr)
    throw std::runtime_error(file + ": scenario.model must be \"rocket6dof\", got \"" + sc.model +
                             "\"");
  if (!(settings->controller.vehicle.glide_slope < std::numbers::pi / 2.0))
    throw std::runtime_error(file +
                             ": model.glide_slope_deg must be < 90 (no glide slope to "
                             "sweep)");
  std::string csv =
      "p1,p2,feasible,landed,outcome,final_time,infeasible_steps,failed_steps,"
      "first_failure_time,min_glide_margin,landing_error,touchdown_speed\n";
  int feasible_cells = 0, landed_cells = 0;
  for (int i = 0; i < g1.n; ++i) {
    for (int j = 0; j < g2.n; ++j) {
      const double p1 = g1.at(i), p2 = g2.at(j);
      // Base mode uses p_fixed as given (no [p_min, p_max] check): the grid may leave the
      // HOCLBF's real-root box on purpose.
      settings->controller.mode = control::Mode::Base;
      settings->controller.glide_slope.p_fixed = {p1, p2};
      sc.controller_mode = "base";
      io::rebuild(sc);
      sim::ClosedLoop loop;
      loop.setup(sc.parts.view(), sc.loop, sc.x0);
      const sim::RunSummary sum = loop.run();
      const io::RocketRunMetrics m =
          io::rocket_run_metrics(loop.layout(), loop.log(), sum, loop.settings());
      const bool feasible = m.failed_steps == 0;
      const bool landed = sum.outcome == sim::Outcome::Landed;
      feasible_cells += feasible;
      landed_cells += landed;
      csv += fmt(p1) + "," + fmt(p2) + "," + (feasible ? "1" : "0") + "," + (landed ? "1" : "0") +
             "," + m.outcome + "," + fmt(m.time_of_flight) + "," +
             std::to_string(m.infeasible_steps) + "," + std::to_string(m.failed_steps) + "," +
             fmt(m.first_failure_time) + "," + fmt(m.min_glide_margin) + "," +
             fmt(m.landing_error) + "," + fmt(m.touchdown_speed) + "\n";
      if (!quiet)
        std::cout << "p1 = " << fmt(p1) << ", p2 = " << fmt(p2) << ": "
                  << (feasible ? "feasible" : "INFEASIBLE") << ", " << m.outcome
                  << (feasible ? "" : " (first failure t = " + fmt(m.first_failure_time) + ")")
                  << "\n";
    }
  }
  const std::filesystem::path dir(out_dir);
  std::filesystem::create_directories(dir);
  io::write_file_atomically(dir / "feasibility_map.csv", csv);
  if (!quiet)
    std::cout << feasible_cells << " of " << static_cast<long>(g1.n) * g2.n
              << " cells feasible throughout, " << landed_cells << " landed; wrote "
              << (dir / "feasibility_map.csv").string() << "\n";
  return 0;
}

const hoclbf::app::CommandRegistrar registrar{
    "sweep", "Feasibility map of the base rocket controller over fixed glide-slope (p1, p2)",
    [](CLI::App& sub) {
      auto file = std::make_shared<std::string>("scenarios/rocket_high_velocity_60deg.toml");
      auto out = std::make_shared<std::string>("results/rocket");
      auto p1 = std::make_shared<std::string>("0.5:6:12");
      auto p2 = std::make_shared<std::string>("0.25:4:16");
      auto quiet = std::make_shared<bool>(false);
      sub.add_option("scenario", *file,
                     "Rocket scenario file with a glide slope (default: the 60 deg HOCLBF file)");
      sub.add_option("--out", *out, "Output folder (default results/rocket)");
      sub.add_option("--p1", *p1, "Grid of p1~ as a:b:n (default 0.5:6:12)");
      sub.add_option("--p2", *p2, "Grid of p2~ as a:b:n (default 0.25:4:16)");
      sub.add_flag("--quiet", *quiet, "Print nothing on success");
      return [file, out, p1, p2, quiet]() { return sweep(*file, *out, *p1, *p2, *quiet); };
    }};

}  // namespace
