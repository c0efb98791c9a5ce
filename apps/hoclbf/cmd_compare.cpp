// `hoclbf compare [--out DIR] [SCENARIO...]`: runs rocket scenario files through the closed
// loop and tabulates them per controller and scenario (docs/rocket.md §7): outcome, time of
// flight, fuel used, landing error, touchdown speed, minimum glide-slope margin, infeasible
// steps, per-step time median/p99. Writes DIR/comparison.md, DIR/comparison.csv and each
// run's run.csv + summary.json under DIR/<scenario name>/. A DIR/scvx_summary.json (written
// by the SCvx baseline, schema in docs/rocket.md §7) adds its row.
//
// This file also registers the "rocket6dof" scenario model for the whole program (so
// `hoclbf run scenarios/rocket_*.toml` works): the registry's built-ins live in a file the
// rocket does not own, and the program's subcommand files are always linked in.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "hoclbf/io/run_output.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace {

// Static registration: runs before main(); register_rocket6dof_model() is idempotent.
const bool rocket_model_registered = [] {
  try {
    hoclbf::io::register_rocket6dof_model();
    return true;
  } catch (const std::exception& e) {
    std::cerr << "hoclbf: warning: model rocket6dof not registered: " << e.what() << "\n";
    return false;
  }
}();

const std::vector<std::string> kDefaultScenarios{
    "scenarios/rocket_high_velocity_60deg.toml", "scenarios/rocket_high_velocity_60deg_base.toml",
    "scenarios/rocket_glide_slope_90deg.toml",   "scenarios/rocket_glide_slope_75deg.toml",
    "scenarios/rocket_glide_slope_60deg.toml",   "scenarios/rocket_glide_slope_45deg.toml",
    "scenarios/rocket_szmuk_70deg.toml"};

struct Row {
  std::string scenario, controller;
  hoclbf::io::RocketRunMetrics m;
};

const char* const kColumns[] = {"scenario",        "controller",       "outcome",
                                "time_of_flight",  "fuel_used",        "landing_error",
                                "touchdown_speed", "min_glide_margin", "infeasible_steps",
                                "failed_steps",    "step_median_us",   "step_p99_us"};

std::string fmt(double v, const char* f = "%.4g") {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::vector<std::string> cells(const Row& r) {
  const auto& m = r.m;
  return {r.scenario,
          r.controller,
          m.outcome,
          fmt(m.time_of_flight),
          fmt(m.fuel_used),
          fmt(m.landing_error),
          fmt(m.touchdown_speed),
          fmt(m.min_glide_margin),
          std::to_string(m.infeasible_steps),
          std::to_string(m.failed_steps),
          fmt(m.step_median_us, "%.1f"),
          fmt(m.step_p99_us, "%.1f")};
}

// A number of scvx_summary.json (null or absent = not applicable → NaN).
double json_number(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.contains(key) || j[key].is_null()) return std::nan("");
  if (!j[key].is_number())
    throw std::runtime_error(file + ": \"" + key + "\" must be a number or null, got " +
                             j[key].dump());
  return j[key].get<double>();
}

Row read_scvx_row(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file.string() + ": not JSON: " + e.what());
  }
  const std::string f = file.string();
  if (!j.is_object() || !j.contains("scenario") || !j["scenario"].is_string() ||
      !j.contains("outcome") || !j["outcome"].is_string())
    throw std::runtime_error(f + ": needs string fields \"scenario\" and \"outcome\"");
  Row r;
  r.scenario = j["scenario"].get<std::string>();
  r.controller = j.value("controller", std::string("scvx"));
  r.m.outcome = j["outcome"].get<std::string>();
  r.m.time_of_flight = json_number(j, "time_of_flight", f);
  r.m.fuel_used = json_number(j, "fuel_used", f);
  r.m.landing_error = json_number(j, "landing_error", f);
  r.m.touchdown_speed = json_number(j, "touchdown_speed", f);
  r.m.min_glide_margin = json_number(j, "min_glide_margin", f);
  const double inf = json_number(j, "infeasible_steps", f);
  const double failed = json_number(j, "failed_steps", f);
  r.m.infeasible_steps = std::isnan(inf) ? 0 : static_cast<long>(inf);
  r.m.failed_steps = std::isnan(failed) ? 0 : static_cast<long>(failed);
  r.m.step_median_us = json_number(j, "step_median_us", f);
  r.m.step_p99_us = json_number(j, "step_p99_us", f);
  return r;
}

std::string csv_table(const std::vector<Row>& rows) {
  std::string out;
  for (const char* c : kColumns) out += (out.empty() ? "" : ",") + std::string(c);
  out += "\n";
  for (const auto& r : rows) {
    const auto c = cells(r);
    for (std::size_t i = 0; i < c.size(); ++i) out += (i ? "," : "") + c[i];
    out += "\n";
  }
  return out;
}

std::string md_table(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "# Rocket landing comparison\n\n"
       "time of flight and fuel (m(0) - m(t_f)) in the nondimensional units of "
       "docs/method.md §8; landing error = lateral distance to the pad at the end; "
       "min glide margin = min h = r'Mr over control steps and integrator sub-steps after "
       "entering the cone (blank: no glide slope); step time = derivatives + program update "
       "+ solve, wall clock.\n\n";
  o << "| scenario | controller | outcome | t_f | fuel | landing error | touchdown speed | "
       "min glide margin | infeasible | failed | step median [us] | step p99 [us] |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const auto c = cells(r);
    o << "|";
    for (const auto& s : c) o << " " << (s.empty() ? "—" : s) << " |";
    o << "\n";
  }
  return o.str();
}

int compare(std::vector<std::string> files, const std::string& out_dir, bool quiet, bool force) {
  using namespace hoclbf;
  if (!rocket_model_registered) throw std::runtime_error("model rocket6dof is not registered");
  if (files.empty()) files = kDefaultScenarios;
  const std::filesystem::path dir(out_dir);
  std::vector<Row> rows;
  for (const auto& file : files) {
    io::Scenario sc = io::load_scenario(file);
    if (sc.model != "rocket6dof")
      throw std::runtime_error(file + ": model \"" + sc.model +
                               "\" is not rocket6dof (compare tabulates rocket runs)");
    io::check_run_output_dir(dir / sc.name, force);
    sim::ClosedLoop loop;
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
    const sim::RunSummary sum = loop.run();
    const io::RunInfo info{sc.name, sc.file, sc.model, sc.controller_mode, sc.description};
    io::write_run_outputs(dir / sc.name, info, loop.layout(), loop.log(), sum, loop.settings(),
                          nlohmann::json::object(), force);
    Row r{sc.name, sc.controller_mode.empty() ? "hoclbf" : sc.controller_mode,
          io::rocket_run_metrics(loop.layout(), loop.log(), sum, loop.settings())};
    if (!quiet)
      std::cout << sc.name << " (" << r.controller << "): " << r.m.outcome
                << " at t = " << fmt(r.m.time_of_flight) << ", " << r.m.infeasible_steps
                << " infeasible steps\n";
    rows.push_back(std::move(r));
  }
  const std::filesystem::path scvx = dir / "scvx_summary.json";
  if (std::filesystem::exists(scvx)) rows.push_back(read_scvx_row(scvx));
  std::filesystem::create_directories(dir);
  io::write_file_atomically(dir / "comparison.csv", csv_table(rows));
  io::write_file_atomically(dir / "comparison.md", md_table(rows));
  if (!quiet) {
    std::cout << md_table(rows);
    std::cout << "wrote " << (dir / "comparison.md").string() << ", "
              << (dir / "comparison.csv").string() << "\n";
  }
  return 0;
}

const hoclbf::app::CommandRegistrar registrar{
    "compare", "Run rocket scenarios and tabulate them (comparison.md, comparison.csv)",
    [](CLI::App& sub) {
      auto files = std::make_shared<std::vector<std::string>>();
      auto out = std::make_shared<std::string>("results/rocket");
      auto quiet = std::make_shared<bool>(false);
      sub.add_option("scenarios", *files,
                     "Rocket scenario files (default: the 60 deg HOCLBF and base files, the "
                     "four glide-slope files and the Szmuk case)");
      sub.add_option("--out", *out, "Output folder (default results/rocket)");
      sub.add_flag("--quiet", *quiet, "Print nothing on success");
      auto force = std::make_shared<bool>(false);
      sub.add_flag("--force", *force,
                   "Replace a scenario's run folder even when it holds files `hoclbf run` does "
                   "not write (they are removed)");
      return [files, out, quiet, force]() { return compare(*files, *out, *quiet, *force); };
    }};

}  // namespace
