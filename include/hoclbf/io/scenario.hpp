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
//   // a new model:
//   hoclbf::io::register_model("my_model", [](hoclbf::io::ModelContext& ctx) {
//     double k = ctx.model.number("gain", 1.0, hoclbf::io::Check::Positive);
//     hoclbf::sim::OwnedLoopParts parts;
//     parts.plant = std::make_unique<MyPlant>(k);
//     parts.law = std::make_unique<MyLaw>();
//     return parts;
//   });
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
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
  TableReader& initial;     ///< [initial]
  TableReader& target;      ///< [target]
  std::string scenario_name;
};

/// Returns at least a plant and a control law (events, disturbance, sensing optional).
using ModelBuilder = std::function<sim::OwnedLoopParts(ModelContext&)>;

/// Adds a model; throws std::invalid_argument if the name is taken or the builder empty.
void register_model(std::string name, ModelBuilder builder);
/// The builder registered under name, or nullptr. The built-in models (example1,
/// adaptive_cruise, and every model listed in src/io/scenario_models.cpp) are always there.
const ModelBuilder* find_model(std::string_view name);
/// Every registered model name, sorted.
std::vector<std::string> model_names();

struct Scenario {
  std::string file;             ///< as given to load_scenario
  std::string name;             ///< [scenario] name
  std::string description;      ///< [scenario] description (may be empty)
  std::string model;            ///< [scenario] model
  std::string controller_mode;  ///< [controller] mode as read by the builder ("" if none)
  sim::OwnedLoopParts parts;  ///< plant, control law, event rule of the model
  Eigen::VectorXd x0;
  sim::LoopSettings loop;
  std::filesystem::path output_dir;  ///< [output] dir, default results/<name>
};

/// Reads and validates a scenario file; throws ScenarioError ("file:line: key message").
Scenario load_scenario(const std::filesystem::path& file);
/// The same from text; `file` is the name used in messages.
Scenario parse_scenario(std::string_view text, const std::string& file);

}  // namespace hoclbf::io
