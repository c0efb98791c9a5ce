// `hoclbf run SCENARIO.toml [--out DIR] [--force] [--dump-failed DIR]`: one closed-loop run of a
// scenario file (docs/scenarios.md), writing run.csv + summary.json into an output folder that
// is replaced as one unit (docs/simulation.md §Outputs, §Output folders).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "command_registry.hpp"
#include "hoclbf/io/conic_json.hpp"
#include "hoclbf/io/output_folder.hpp"
#include "hoclbf/io/run_output.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace {

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// The --dump-failed folder is an output folder of its own (io/output_folder.hpp): it holds
// this run's dumps and nothing else, replaced as one unit after the run.
const hoclbf::io::OutputKind kDumpKind{"hoclbf run --dump-failed", {"step_*"}};

// The most --max-dumps: the dumps are held in memory until the run ends (a rocket step's
// program is a few tens of KB).
constexpr int kMaxDumps = 1000;

struct Dump {
  std::string name;  // "step_<k>_<status>_t<t>.json"
  std::string text;
};

// Renders the program of the step just taken as a `hoclbf solve` file when that step failed,
// so a user can re-solve it (verbose) and see which constraints conflict. Runs after the
// step, outside the allocation-free path; at most `max_dumps` of them.
void dump_if_failed(const hoclbf::sim::ClosedLoop& loop, const hoclbf::sim::ControlLaw& law,
                    std::vector<Dump>& dumps, int max_dumps) {
  using namespace hoclbf;
  const sim::RunLog& log = loop.log();
  if (static_cast<int>(dumps.size()) >= max_dumps || log.rows == 0) return;
  const auto k = static_cast<std::size_t>(log.rows - 1);
  const auto* program = dynamic_cast<const sim::ProgramSource*>(&law);
  if (sim::is_ok(log.status[k]) || program == nullptr) return;
  const std::string name = "step_" + std::to_string(k) + "_" +
                           std::string(sim::to_string(log.status[k])) + "_t" +
                           fmt(log.time(static_cast<Eigen::Index>(k)));
  io::ConicProblemFile file;
  file.name = name;
  file.problem = program->latest_program();
  file.settings = program->latest_program_settings();
  dumps.push_back({name + ".json", io::format_conic_problem(file, name + ".json")});
}

// Exit codes of `hoclbf run` (docs/simulation.md §Outputs); 1 stays bad input / I/O errors.
int run_exit_code(hoclbf::sim::Outcome outcome) {
  using hoclbf::sim::Outcome;
  switch (outcome) {
    case Outcome::Converged:
    case Outcome::Landed:
    case Outcome::Stopped:
      return 0;
    case Outcome::Failed:
      return 2;
    case Outcome::TimeLimit:
      return 3;
    case Outcome::ConvergedUnsafe:
    case Outcome::LandedUnsafe:
      return 4;
  }
  return 2;
}

// True when `inner` is `outer` or lies below it (both made absolute and canonical as far as
// they exist).
bool is_within(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  namespace fs = std::filesystem;
  std::error_code ec, ec_outer;
  const fs::path i = fs::weakly_canonical(fs::absolute(inner), ec);
  const fs::path o = fs::weakly_canonical(fs::absolute(outer), ec_outer);
  if (ec || ec_outer) return false;
  auto ii = i.begin();
  auto oi = o.begin();
  while (oi != o.end() && !oi->empty() && ii != i.end() && *oi == *ii) ++oi, ++ii;
  return oi == o.end() || oi->empty();
}

// Each of the run's two folders is replaced as a whole, so neither may lie inside the other.
void check_dump_nesting(const std::filesystem::path& dump, const std::filesystem::path& out) {
  const std::string what = "--dump-failed " + dump.string() + ": ";
  if (is_within(dump, out))
    throw std::runtime_error(what + "is inside the output folder " + out.string() +
                             ", which the run's files replace as a whole; give a folder "
                             "outside it");
  if (is_within(out, dump))
    throw std::runtime_error(what + "holds the output folder " + out.string() +
                             ", but the dumps replace their folder as a whole; give a folder "
                             "outside it");
}

// The --dump-failed folder, checked before the run so that a bad path is an error up front
// instead of a failure that ends the run and loses its results.
void check_dump_dir(const std::filesystem::path& dump, bool force) {
  namespace fs = std::filesystem;
  const std::string what = "--dump-failed " + dump.string() + ": ";
  std::error_code ec;
  const fs::file_status st = fs::status(dump, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw std::runtime_error(what + "exists and is not a folder");
  try {
    hoclbf::io::check_output_folder(dump, kDumpKind, force);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("--dump-failed " + std::string(e.what()));
  }
}

int run(const std::string& file, const std::string& out_dir, const std::string& dump_dir,
        int max_dumps, bool quiet, bool force) {
  using namespace hoclbf;
  io::Scenario sc = io::load_scenario(file);
  const std::filesystem::path dir =
      out_dir.empty() ? sc.output_dir : std::filesystem::path(out_dir);
  // Every output path is checked before the run, so a long run never ends in an error (the
  // two folders' nesting first: the checks create the folders' parents).
  if (!dump_dir.empty()) check_dump_nesting(dump_dir, dir);
  io::check_run_output_dir(dir, force);
  if (!dump_dir.empty()) check_dump_dir(dump_dir, force);
  const auto* rocket = std::any_cast<io::RocketModelSettings>(&sc.model_settings);
  if (rocket != nullptr) {
    // A start inside the cone that no thrust can keep there (docs/rocket.md §Viability).
    const models::RocketViability v = models::rocket_viability(rocket->controller.vehicle, sc.x0);
    if (!v.viable())
      std::cerr << "hoclbf: warning: " << sc.file
                << ": the start cannot be kept inside the glide-slope cone: closing on the wall "
                   "at "
                << fmt(v.closing_speed) << " from " << fmt(v.wall_distance)
                << " away (time to wall " << fmt(v.time_to_wall) << "), braking at most "
                << fmt(v.braking) << " needs " << fmt(v.time_to_stop) << ": margin "
                << fmt(v.margin) << "\n";
  }
  // A time limit past the step limit is no error (the run may well end first), but say so.
  if (const double steps = std::ceil(sc.loop.t_max / sc.loop.dt); !(steps <= sim::kMaxControlSteps))
    std::cerr << "hoclbf: warning: " << sc.file << ": t_max / dt = " << fmt(steps)
              << " control steps, more than the limit of "
              << static_cast<long>(sim::kMaxControlSteps)
              << ": the run ends by t = " << fmt(sim::kMaxControlSteps * sc.loop.dt)
              << " at the latest (outcome time_limit)\n";
  sim::ClosedLoop loop;
  loop.setup(sc.parts.view(), sc.loop, sc.x0);
  std::vector<Dump> dumps;
  bool dumping = !dump_dir.empty();
  while (loop.step()) {
    if (!dumping) continue;
    try {
      dump_if_failed(loop, *sc.parts.law, dumps, max_dumps);
    } catch (const std::exception& e) {
      // A diagnostic aid: its failure must not cost the run its results.
      std::cerr << "hoclbf: warning: --dump-failed: " << e.what()
                << "; no further programs are dumped\n";
      dumping = false;
    }
  }
  const sim::RunSummary sum = loop.summary();
  const io::RunInfo info{sc.name, sc.file, sc.model, sc.controller_mode, sc.description};
  nlohmann::json extra = nlohmann::json::object();
  if (rocket != nullptr)
    extra["rocket"] =
        io::rocket_summary_json(*rocket, sc.x0, loop.layout(), loop.log(), sum, loop.settings());
  if (const scvx::RocketPlanner* planner = io::rocket_planner(*sc.parts.law))
    extra["plan"] = io::rocket_plan_json(*planner);
  const auto paths = io::write_run_outputs(dir, info, loop.layout(), loop.log(), sum,
                                           loop.settings(), extra, force);
  // The dump folder holds this run's dumps only (none: an empty folder), never an older run's.
  bool dumps_written = false;
  if (!dump_dir.empty()) {
    std::vector<io::OutputFile> files;
    for (const Dump& d : dumps) files.push_back({d.name, d.text});
    try {
      io::write_output_folder(dump_dir, kDumpKind, force, files);
      dumps_written = true;
    } catch (const std::exception& e) {
      std::cerr << "hoclbf: warning: --dump-failed " << e.what() << "; the run's results are in "
                << dir.string() << "\n";
    }
  }

  if (!quiet) {
    std::cout << "scenario " << sc.name << " (model " << sc.model
              << (sc.controller_mode.empty() ? "" : ", mode " + sc.controller_mode)
              << "): " << sim::to_string(sum.outcome) << " at t = " << fmt(sum.final_time)
              << " after " << sum.steps << " control steps (" << sum.substeps
              << " integrator sub-steps)\n";
    std::cout << "  reason: " << sum.reason << "\n";
    std::cout << "  final distance to target: " << fmt(sum.final_error) << "\n";
    for (const auto& m : sum.safety)
      std::cout << "  safety " << m.name << ": min " << fmt(m.at_steps.value)
                << " at steps (t = " << fmt(m.at_steps.time) << "), " << fmt(m.at_substeps.value)
                << " at sub-steps (t = " << fmt(m.at_substeps.time) << ")"
                << (std::min(m.at_steps.value, m.at_substeps.value) < 0.0 ? "  VIOLATED" : "")
                << "\n";
    std::cout << "  steps:";
    for (int i = 0; i < sim::kStepStatusCount; ++i)
      if (const long c = sum.status_counts[static_cast<std::size_t>(i)]; c > 0)
        std::cout << " " << sim::to_string(static_cast<sim::StepStatus>(i)) << " " << c;
    const long law_fallback =
        sum.action_counts[static_cast<std::size_t>(sim::PolicyAction::LawFallback)];
    std::cout << "; failure policy " << sim::to_string(sc.loop.failure_policy) << " applied "
              << sum.steps - sum.action_counts[0] - law_fallback << " times\n";
    if (sum.fallback_steps > 0) {
      std::cout << "  fallback: " << sum.fallback_steps << " steps (";
      for (std::size_t i = 0; i < sum.fallback_levels.size(); ++i)
        std::cout << (i ? ", " : "") << "level " << i + 1 << ": " << sum.fallback_levels[i];
      std::cout << "), largest slack " << fmt(sum.max_slack)
                << " at t = " << fmt(sum.max_slack_time) << "\n";
    }
    if (sum.first_failure.present())
      std::cout << "  first failed step: t = " << fmt(sum.first_failure.time) << ": "
                << sim::to_string(sum.first_failure.status) << " — " << sum.first_failure.message
                << "\n";
    std::cout << "  step time (derivatives + update + solve): median "
              << fmt(sum.step_time.median_us) << " us, p99 " << fmt(sum.step_time.p99_us)
              << " us, max " << fmt(sum.step_time.max_us) << " us\n";
    std::cout << "  wrote " << paths.csv.string() << ", " << paths.summary.string() << "\n";
    if (dumps_written && !dumps.empty())
      std::cout << "  dumped " << dumps.size() << " failed step program(s) to " << dump_dir
                << " (re-solve with: hoclbf solve FILE --verbose)\n";
  }
  // An unsuccessful run is a result, not a usage error; each kind gets its own code.
  return run_exit_code(sum.outcome);
}

const hoclbf::app::CommandRegistrar registrar{
    "run", "Run a scenario file in closed loop; writes run.csv and summary.json",
    [](CLI::App& sub) {
      auto file = std::make_shared<std::string>();
      auto out = std::make_shared<std::string>();
      auto quiet = std::make_shared<bool>(false);
      auto dump = std::make_shared<std::string>();
      auto max_dumps = std::make_shared<int>(10);
      sub.add_option("scenario", *file, "Scenario file (TOML, see docs/scenarios.md)")->required();
      sub.add_option("--out", *out,
                     "Output folder (default: [output] dir of the scenario, "
                     "else results/<scenario name>)");
      sub.add_flag("--quiet", *quiet, "Print nothing on success");
      sub.add_option("--dump-failed", *dump,
                     "Write the conic program of each failed step (infeasible, nonconvex, "
                     "solver failure) into this folder as a `hoclbf solve` JSON file; the "
                     "folder is replaced as a whole and holds this run's dumps only");
      sub.add_option("--max-dumps", *max_dumps,
                     "At most this many dumped steps (default 10, at most " +
                         std::to_string(kMaxDumps) + ")")
          ->check(CLI::Range(1, kMaxDumps));
      auto force = std::make_shared<bool>(false);
      sub.add_flag("--force", *force,
                   "Replace the output folder (and the --dump-failed folder) even when it "
                   "holds files `hoclbf run` does not write (they are removed)");
      return [file, out, dump, max_dumps, quiet, force]() {
        return run(*file, *out, *dump, *max_dumps, *quiet, *force);
      };
    }};

}  // namespace
