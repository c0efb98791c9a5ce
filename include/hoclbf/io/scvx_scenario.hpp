// hoclbf::io — the SCvx scenario files of `hoclbf scvx` (scenarios/scvx_*.toml; schema:
// docs/scvx.md §8). Read with the strict TableReader: a wrong type, an out-of-range value or
// an unknown key is a ScenarioError "FILE:LINE: table.key message".
//
//   [scenario]  name, case ("szmuk" | "paper60": the base every other table overrides),
//               description
//   [vehicle]   the rocket's parameters (io/rocket_vehicle.hpp), and tilt_max_deg
//   [initial]   mass, position, velocity (body), attitude, rate
//   [target]    position, velocity (body), attitude, rate: exactly the listed groups are imposed
//   [scvx]      scvx::Settings (K, objective, weights, tolerances, trust region, ...),
//               t_f_guess, samples_per_interval
//   [output]    dir
// The problem and settings read are checked with scvx::validate as well (their errors are
// prefixed "FILE: ").
//
// Usage:
//   hoclbf::io::ScvxScenario sc = hoclbf::io::load_scvx_scenario("scenarios/scvx_paper60.toml");
//   hoclbf::scvx::Solver solver;
//   solver.setup(sc.problem, sc.settings);
//   const hoclbf::scvx::Result& r = solver.solve();
//   hoclbf::io::write_scvx_outputs(sc.out_dir, sc.problem, sc.settings, r,
//                                  hoclbf::scvx::reintegrate(sc.problem, r,
//                                                            sc.samples_per_interval));
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::io {

/// One SCvx run: what to solve, how, and where its outputs go.
struct ScvxScenario {
  std::string file;                 ///< the file read ("" for a built-in case)
  std::string base_case = "szmuk";  ///< [scenario] case
  std::string description;          ///< [scenario] description
  scvx::LandingProblem problem;     ///< problem.name = [scenario] name (default: the case)
  scvx::Settings settings;
  std::string out_dir;            ///< [output] dir (default "results/scvx_<name>")
  int samples_per_interval = 10;  ///< [scvx] samples_per_interval of the re-integration
  /// [scvx] continuous_time was in the file; without it the setting follows the objective
  /// (default_continuous_time), also when the command line changes the objective.
  bool continuous_time_given = false;
};

/// The file's default of [scvx] continuous_time (docs/scvx.md §3.3): on for minimum time;
/// off for minimum fuel, whose optimum rides ‖T‖ = T_min with the thrust turning between
/// nodes and whose between-node enforcement does not converge yet (the dense check is still
/// reported).
bool default_continuous_time(scvx::Objective objective) noexcept;

/// The built-in cases by name: "szmuk" (scvx::szmuk_case) or "paper60" (scvx::paper60_case),
/// with default settings and out_dir "results/scvx_<name>". Throws std::invalid_argument
/// for another name.
ScvxScenario builtin_scvx_scenario(std::string_view case_name);

/// Reads an SCvx scenario file. Throws ScenarioError (cannot open, TOML syntax, schema).
ScvxScenario load_scvx_scenario(const std::filesystem::path& file);
/// Parses the text of an SCvx scenario file; `file` names it in messages.
ScvxScenario parse_scvx_scenario(std::string_view text, const std::string& file);

}  // namespace hoclbf::io
