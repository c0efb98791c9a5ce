// Shared pieces of the rocket tests: scenario paths, a scenario's controller, and the
// settings and landing rule read straight from a file (the reference the runs are checked
// against, independent of what the scenario builder made of them).
#pragma once

#include <toml++/toml.h>

#include <string>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/models/rocket_landing.hpp"
#include "hoclbf/sim/controller_law.hpp"

namespace hoclbf::rocket_test {

inline std::string scenario_path(const std::string& name) {
  return std::string(HOCLBF_SCENARIO_DIR) + "/" + name;
}

inline io::Scenario load(const std::string& name) {
  return io::load_scenario(scenario_path(name));
}

/// The rocket controller inside a "rocket6dof" scenario's control law.
inline control::Controller& controller_of(io::Scenario& sc) {
  return dynamic_cast<sim::ControllerLaw&>(*sc.parts.law).controller();
}
inline const control::Controller& controller_of(const io::Scenario& sc) {
  return dynamic_cast<const sim::ControllerLaw&>(*sc.parts.law).controller();
}

/// [model], [model.landing] and [controller] of a rocket scenario file, read directly.
struct FileSettings {
  models::RocketHoclbfSettings settings;
  models::RocketLandingRule landing;
};

inline FileSettings read_file_settings(const std::string& name) {
  const std::string path = scenario_path(name);
  const toml::table root = toml::parse_file(path);
  io::TableReader model(root["model"].as_table(), "model", path);
  io::TableReader controller(root["controller"].as_table(), "controller", path);
  FileSettings out;
  out.landing = io::read_rocket_landing(model);
  out.settings = io::read_rocket_settings(model, controller, out.landing);
  return out;
}

}  // namespace hoclbf::rocket_test
