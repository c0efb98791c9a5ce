// hoclbf::io — the "rocket6dof" scenario files (scenarios/rocket_*.toml; schema and every
// chosen number with its reason: docs/rocket.md). Every tunable of the rocket controller is
// read from the file; a missing key falls back to the documented default of
// models::RocketHoclbfSettings, an unknown key is an error naming file, line and key.
//
// The files run through the generic scenario parser and the sim layer's closed loop (model
// "rocket6dof", builder build_rocket6dof): the vehicle is the plant, the rocket controller
// (models::make_rocket_controller) the control law, the landing rule the event rule.
//
// Usage:
//   hoclbf::io::Scenario sc = hoclbf::io::load_scenario("scenarios/rocket_x.toml");
//   hoclbf::sim::ClosedLoop loop;
//   loop.setup(sc.parts.view(), sc.loop, sc.x0);
//   auto metrics = hoclbf::io::rocket_run_metrics(loop.layout(), loop.log(), loop.run(),
//                                                 loop.settings());
#pragma once

#include <Eigen/Core>
#include <any>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/models/rocket_landing.hpp"
#include "hoclbf/models/rocket_mismatch.hpp"
#include "hoclbf/scvx/rocket_planner.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace hoclbf::io {

/// Reads [model] and [controller] (with its sub-tables) into settings; marks every key read.
/// [controller] is the grammar of every model (scenario_controller.hpp: mode,
/// [controller.solver], [controller.clf.<name>], [controller.cbf.<name>]) without
/// input_weight, plus the rocket's thrust_weight, tracking_weight and [controller.guidance].
/// A key of the old rocket grammar ([controller.position], solver_max_iter, …) is an error
/// that names its new place. [model.landing] is left to read_rocket_landing(); `landing` is
/// its rule: [model] glide_slope_ground_radius defaults to 0.4 × its pad_radius and may not
/// exceed it (the glide-slope cone must meet the ground inside the pad, docs/rocket.md §1).
/// [controller.guidance.plan] (law = "scvx_plan" only; an error with another law) goes to
/// *planner when given (docs/rocket.md §3.3).
models::RocketHoclbfSettings read_rocket_settings(TableReader& model, TableReader& controller,
                                                  const models::RocketLandingRule& landing = {},
                                                  scvx::RocketPlannerSettings* planner = nullptr);

/// Reads [model.landing] (stop_epsilon, pad_radius, speed_max, tilt_max_deg, rate_max).
models::RocketLandingRule read_rocket_landing(TableReader& model);

/// The rocket plant's signal names: state m, r, v, q, omega; input T; disturbance
/// F.{x,y,z} (inertial force) and tau.{x,y,z} (body torque).
sim::PlantLayout rocket_plant_layout();
/// The "arrival" and "ground" events of the landing rule and their verdicts (landed when the
/// touchdown is within every threshold, docs/rocket.md §5).
std::unique_ptr<sim::EventRule> rocket_landing_event_rule(const models::RocketLandingRule& rule,
                                                          const Eigen::Vector3d& r_f);

/// The settings of a "rocket6dof" scenario: what read_rocket6dof() finds in the file and
/// build_rocket6dof() turns into the closed loop's parts (Scenario::model_settings holds one;
/// change it and io::rebuild() the scenario, as `hoclbf sweep` does).
struct RocketModelSettings {
  models::RocketHoclbfSettings controller;  ///< [model] vehicle and [controller]
  models::RocketLandingRule landing;        ///< [model.landing]
  Eigen::VectorXd x_nominal;                ///< the relative-degree check's state ([initial])
  /// [plant]: the true vehicle relative to controller.vehicle; nullopt (no [plant] table):
  /// the plant is the controller's own model.
  std::optional<models::RocketMismatch> plant;
  /// law = "scvx_plan": the online planner's settings ([controller.guidance.plan]); each
  /// build_rocket6dof() makes its own planner from them.
  std::optional<scvx::RocketPlannerSettings> planner;
};

/// The online planner of a law built by build_rocket6dof() with law = "scvx_plan" (nullptr
/// for any other law).
const scvx::RocketPlanner* rocket_planner(const sim::ControlLaw& law) noexcept;
/// Its replan records and plan switches as JSON (summary.json's "plan"): per replan the
/// request and activation times, status, iterations, duration and wall time, and the
/// median and p99 of the re-plans' wall time.
nlohmann::json rocket_plan_json(const scvx::RocketPlanner& planner);

/// Reads [plant] (docs/scenarios.md: m_dry, mass_offset, alpha, J_diag, J_scale, r_T_offset,
/// thrust_scale, thrust_misalignment_deg, gimbal_bias_deg) relative to the controller's
/// vehicle; nullopt when the table is absent.
std::optional<models::RocketMismatch> read_rocket_plant(TableReader& plant,
                                                        const models::Rocket6DoFParameters& model);

/// Phase 1 of model "rocket6dof": reads [model] (with [model.landing]) and [controller],
/// checks that [target] r (if given) equals controller.guidance.r_f. Returns a
/// RocketModelSettings.
std::any read_rocket6dof(ModelContext& ctx);
/// Phase 2: the vehicle as the plant, the rocket controller (make_rocket_controller) as the
/// law, the landing rule as the events.
sim::OwnedLoopParts build_rocket6dof(const RocketModelSettings& settings);
sim::OwnedLoopParts build_rocket6dof(const std::any& settings);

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
  long fallback_steps = 0;  ///< steps whose input came from a fallback level (docs/rocket.md)
  double max_slack = 0.0;   ///< largest glide-slope relaxation σ of those steps
};

/// One landing threshold the final state misses: its name in [model.landing], the value, the
/// limit and value − limit.
struct RocketMissedThreshold {
  std::string name;  ///< "pad_radius", "speed_max", "tilt_max_deg" or "rate_max"
  double value = 0.0, limit = 0.0, excess = 0.0;
};
/// The thresholds of `rule` that the touchdown figures miss (empty: all met).
std::vector<RocketMissedThreshold> rocket_missed_thresholds(const models::RocketTouchdown& td,
                                                            const models::RocketLandingRule& rule);

/// The "rocket" object of a rocket run's summary.json (docs/rocket.md §7): fuel_used,
/// landing_error, touchdown_speed, touchdown {lateral, speed, tilt_deg, rate} of the final
/// state, missed thresholds {name: {value, limit, excess}}, fallback_steps, max_slack and the
/// viability check of the initial state x0 (models::rocket_viability).
nlohmann::json rocket_summary_json(const RocketModelSettings& settings, const Eigen::VectorXd& x0,
                                   const sim::SignalLayout& layout, const sim::RunLog& log,
                                   const sim::RunSummary& summary,
                                   const sim::LoopSettings& loop_settings);

/// Computes the figures from the loop's layout, log and summary (state groups m, r, v).
RocketRunMetrics rocket_run_metrics(const sim::SignalLayout& layout, const sim::RunLog& log,
                                    const sim::RunSummary& summary,
                                    const sim::LoopSettings& settings);

}  // namespace hoclbf::io
