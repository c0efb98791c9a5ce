// hoclbf::io — scenario files: one TOML file describes a whole closed-loop run
// (schema and defaults: docs/scenarios.md).
//
// The [scenario] table names a model; the model REGISTRY maps that name to a builder which
// reads its own [model] and [controller] tables and returns the parts of a closed loop: the
// plant, the control law and (optionally) the event rule. The
// generic parser then reads [initial], [target], [simulation] and [output] against the
// system's signal layout. New models plug in with register_model(), without touching the
// parser.
//
// Usage:
//   hoclbf::io::Scenario sc = hoclbf::io::load_scenario("scenarios/example1.toml");
//   hoclbf::sim::ClosedLoop loop;
//   loop.setup(sc.parts.view(), sc.loop, sc.x0);
//   hoclbf::sim::RunSummary sum = loop.run();
//
//   // a new model (one phase; see ModelReader/ModelFactory for two):
//   hoclbf::io::register_model("my_model", [](hoclbf::io::ModelContext& ctx) {
//     double k = ctx.model.number("gain", 1.0, hoclbf::io::Check::Positive);
//     hoclbf::sim::OwnedLoopParts parts;
//     parts.plant = std::make_unique<MyPlant>(k);
//     parts.law = std::make_unique<MyLaw>();
//     return parts;
//   });
#pragma once

#include <any>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/sim/closed_loop.hpp"

namespace hoclbf::io {

/// What a model builder may read. Each reader reports unknown keys after the builder
/// returns, so a builder must read (or mark_used) every key it accepts. `initial` and
/// `target` are shared with the generic parser (a builder may read the target, e.g. for
/// its planner; the parser reads them again against the layout).
struct ModelContext {
  TableReader& model;       ///< [model]
  TableReader& controller;  ///< [controller]
  TableReader& plant;       ///< [plant]: the true vehicle where it differs from [model]
  TableReader& initial;     ///< [initial]
  TableReader& target;      ///< [target]
  std::string scenario_name;
  /// Filled by the model: state groups of 4 entries that hold a unit quaternion. Their
  /// [initial] values are normalised when |norm - 1| <= kQuaternionNormTolerance, else refused.
  std::vector<std::string> unit_quaternion_groups = {};
};

/// One phase: reads the tables and returns at least a plant and a control law (events,
/// disturbance, sensing optional).
using ModelBuilder = std::function<sim::OwnedLoopParts(ModelContext&)>;
/// Two phases: file → settings (any copyable value, e.g. io::RocketModelSettings) …
using ModelReader = std::function<std::any(ModelContext&)>;
/// … → the closed loop's parts. A program may change the settings between the two (a sweep
/// edits a struct, not the file) and build again (rebuild()).
using ModelFactory = std::function<sim::OwnedLoopParts(const std::any& settings)>;

struct ModelDefinition {
  ModelReader read;
  ModelFactory build;
};

/// Adds a two-phase model; throws std::invalid_argument if the name is taken or a function
/// is empty.
void register_model(std::string name, ModelReader read, ModelFactory build);
/// Adds a one-phase model (its scenarios load, but cannot be rebuilt from changed settings).
void register_model(std::string name, ModelBuilder builder);
/// The model registered under name, or nullptr. The built-in models (example1,
/// adaptive_cruise, and every model listed in src/io/scenario_models.cpp) are always there.
const ModelDefinition* find_model(std::string_view name);
/// Every registered model name, sorted.
std::vector<std::string> model_names();

/// [disturbance] and [sensing] as read (docs/scenarios.md). An absent table is nullopt: the
/// model's own part (none for the built-in models) is kept.
struct UncertaintySettings {
  /// One entry per plant disturbance channel (layout().disturbance order).
  std::optional<std::vector<sim::GaussMarkovDisturbance::Channel>> disturbance;
  std::optional<sim::NoisySensing::Settings> sensing;
};

struct Scenario {
  std::string file;             ///< as given to load_scenario
  std::string name;             ///< [scenario] name
  std::string description;      ///< [scenario] description (may be empty)
  std::string model;            ///< [scenario] model
  std::string controller_mode;  ///< [controller] mode as read by the builder ("" if none)
  /// The model's settings as read from the file (two-phase models: their settings struct, to
  /// change and rebuild(); one-phase models: opaque).
  std::any model_settings;
  sim::OwnedLoopParts parts;  ///< plant, control law, event rule: built from model_settings
  Eigen::VectorXd x0;
  sim::LoopSettings loop;
  /// [simulation] seed: the run's random seed (disturbance and sensing noise draw from
  /// streams derived from it; a campaign sets it per run). Default 0.
  std::uint64_t seed = 0;
  /// [disturbance] and [sensing]; built into parts.disturbance / parts.sensing with streams
  /// derived from seed (build_uncertainty()).
  UncertaintySettings uncertainty;
  std::filesystem::path output_dir;  ///< [output] dir, default results/<name>
};

/// Reads and validates a scenario file and builds its parts; throws ScenarioError
/// ("file:line: key message").
Scenario load_scenario(const std::filesystem::path& file);
/// The same from text; `file` is the name used in messages.
Scenario parse_scenario(std::string_view text, const std::string& file);
/// The same from a parsed document (a campaign edits the base scenario's table per run).
/// Messages name `file` and the lines the nodes carry (a node inserted by a program has no
/// line; its table's line is used).
Scenario parse_scenario(const toml::table& doc, const std::string& file);
/// Builds sc.parts again from sc.model_settings (after changing them). The layout (state,
/// input and event names) must not change. Throws ScenarioError naming the file and model, e.g.
/// for a one-phase model or settings the model rejects.
/// Also rebuilds the disturbance and sensing parts (build_uncertainty()).
void rebuild(Scenario& sc);
/// (Re)builds sc.parts.disturbance and sc.parts.sensing from sc.uncertainty and sc.seed
/// (streams sim::derive_seed(seed, sim::kDisturbanceStream / kSensingStream)); a part whose
/// table was absent is left as the model built it. Cheap: a campaign changes sc.seed (or a
/// gust intensity in sc.uncertainty) and calls this between runs. Throws ScenarioError.
void build_uncertainty(Scenario& sc);

}  // namespace hoclbf::io
