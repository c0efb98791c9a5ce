// hoclbf::io — the "rocket6dof" scenario files (scenarios/rocket_*.toml; schema and every
// chosen number with its reason: docs/rocket.md). Every tunable of the rocket controller is
// read from the file; a missing key falls back to the documented default of
// models::RocketHoclbfSettings, an unknown key is an error naming file, line and key.
//
// The same file runs two ways: through the generic scenario parser and the sim layer's
// closed loop (`hoclbf run`; model "rocket6dof", builder build_rocket6dof → sim::RocketSystem),
// and through load_rocket_scenario() for the self-contained test harness.
//
// Usage:
//   hoclbf::io::register_rocket6dof_model();   // once, before io::load_scenario()
//   hoclbf::io::Scenario run = hoclbf::io::load_scenario("scenarios/rocket_x.toml");
//   hoclbf::io::RocketScenario sc = hoclbf::io::load_rocket_scenario("scenarios/rocket_x.toml");
//   hoclbf::models::RocketController ctrl(sc.settings, sc.x0);
//   // sc.dt, sc.t_max, sc.rk4_substeps, sc.stop_epsilon, sc.thresholds: the closed loop
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>

#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/system.hpp"

namespace hoclbf::io {

/// Landing thresholds checked at touchdown (docs/rocket.md §5).
struct RocketLandingThresholds {
  double pad_radius = 0.5;
  double speed_max = 0.3;
  double tilt_max = 0.0872664626;  ///< 5° [rad]
  double rate_max = 0.1;           ///< rad per time unit
};

/// [model.landing]: the stop radius and the landing thresholds (docs/rocket.md §5).
struct RocketLanding {
  double stop_epsilon = 0.1;  ///< ‖r − r_f‖ < ε ends the run (Algorithm 1, method.md §6)
  RocketLandingThresholds thresholds;
};

struct RocketScenario {
  std::string file, name, description;
  models::RocketHoclbfSettings settings;
  Eigen::VectorXd x0;  ///< (m, r_I, v_B, q, ω_B)
  double dt = 0.02;
  double t_max = 40.0;
  int rk4_substeps = 4;
  std::string integrator = "dopri5";  ///< [simulation] integrator ("dopri5" or "rk4")
  double stop_epsilon = 0.1;          ///< [model.landing] stop_epsilon
  RocketLandingThresholds thresholds;
};

/// Reads [model] and [controller] (with its sub-tables) into settings; marks every key read.
/// [model.landing] is left to read_rocket_landing().
models::RocketHoclbfSettings read_rocket_settings(TableReader& model, TableReader& controller);

/// Reads [model.landing] (stop_epsilon, pad_radius, speed_max, tilt_max_deg, rate_max).
RocketLanding read_rocket_landing(TableReader& model);

/// Reads a whole rocket scenario file; throws ScenarioError "file:line: key message".
RocketScenario load_rocket_scenario(const std::filesystem::path& file);
RocketScenario parse_rocket_scenario(std::string_view text, const std::string& file);

/// The scenario-registry builder of model "rocket6dof": reads [model] (with [model.landing])
/// and [controller], checks that [target] r (if given) equals controller.guidance.r_f, and
/// returns a sim::RocketSystem.
std::unique_ptr<sim::ControlledSystem> build_rocket6dof(ModelContext& ctx);

/// Registers "rocket6dof" with the scenario registry unless it is already there (the
/// built-ins of src/io/scenario_models.cpp may list it one day). Safe to call repeatedly.
void register_rocket6dof_model();

/// The comparison figures of one closed-loop rocket run (hoclbf compare / sweep; the table
/// columns of docs/rocket.md §7). NaN where a figure does not exist (no glide slope).
struct RocketRunMetrics {
  std::string outcome;            ///< sim::to_string(summary.outcome)
  double time_of_flight = 0.0;    ///< final time
  double fuel_used = 0.0;         ///< m(0) − m(t_f)
  double landing_error = 0.0;     ///< ‖(r − r_f)_xy‖ at the end (r_f: the [target] r, else 0)
  double touchdown_speed = 0.0;   ///< ‖v‖ at the end
  double min_glide_margin = 0.0;  ///< min h_glide over control steps and sub-steps
  long infeasible_steps = 0;      ///< control steps whose program was infeasible
  long failed_steps = 0;          ///< control steps that were not Ok / ReducedAccuracy
  double first_failure_time = 0.0;  ///< t of the first such step (NaN: none)
  bool substep_violation = false;   ///< some safety function < 0 at a sub-step
  double step_median_us = 0.0, step_p99_us = 0.0;
};

/// Computes the figures from the loop's layout, log and summary (state groups m, r, v).
RocketRunMetrics rocket_run_metrics(const sim::SignalLayout& layout, const sim::RunLog& log,
                                    const sim::RunSummary& summary,
                                    const sim::LoopSettings& settings);

}  // namespace hoclbf::io
