// Built-in model builders of the scenario registry (docs/scenarios.md §Models). Each builder
// reads its own [model] table, lets [controller] override the model's recommended controller
// (scenario_controller.hpp), and returns the closed loop's parts: the plant (the model's own
// dynamics) and the controller as the control law.
//
// A new model: write `sim::OwnedLoopParts build_<name>(ModelContext&)`
// in its own src/io/scenario_<name>.cpp (as rocket6dof does) and add one register_model line
// below (or call register_model() from the program before loading a scenario).
#include <memory>

#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_controller.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/models/adaptive_cruise.hpp"
#include "hoclbf/models/example1.hpp"
#include "hoclbf/sim/controller_law.hpp"
#include "hoclbf/sim/plant.hpp"

namespace hoclbf::io {

namespace {

// The initial state when the file gives it (used as the controller's nominal state for its
// relative-degree check); the generic parser reports a missing or malformed one later.
Eigen::VectorXd nominal_state(TableReader& initial, const sim::PlantLayout& names,
                              const Eigen::VectorXd& fallback) {
  Eigen::VectorXd x = fallback;
  for (const auto& g : names.state_groups) {
    if (!initial.has(g.name)) return fallback;
    try {
      x.segment(g.offset, g.size) = initial.vector(g.name, g.size);
    } catch (const ScenarioError&) {
      return fallback;
    }
  }
  return x;
}

// The plant is the controller's own model (no mismatch): the same System for both.
sim::OwnedLoopParts controller_parts(control::Controller ctrl, sim::PlantLayout names) {
  sim::OwnedLoopParts parts;
  parts.plant = std::make_unique<sim::SystemPlant>(ctrl.system(), std::move(names));
  parts.law = std::make_unique<sim::ControllerLaw>(std::move(ctrl));
  return parts;
}

sim::OwnedLoopParts build_example1(ModelContext& ctx) {
  namespace ex = models::example1;
  ex::Parameters p;
  p.growth = ctx.model.number("growth", p.growth, Check::Finite);
  p.gain = ctx.model.number("gain", p.gain, Check::Finite);
  p.rate = ctx.model.number("rate", p.rate, Check::Positive);

  std::vector<control::ClfSpec> clfs{ex::make_clf(p)};
  std::vector<control::CbfSpec> cbfs;
  control::ControllerSettings settings;
  settings.mode = control::Mode::Base;  // the paper's Example 1: c = 20 fixed
  read_controller_table(ctx.controller, clfs, cbfs, settings, 2);

  sim::PlantLayout names{{"x1", "x2"}, {{"x", 0, 2}}, {"u1", "u2"}, {}};
  const Eigen::VectorXd x_nom = nominal_state(ctx.initial, names, ex::initial_state());
  control::Controller ctrl(ex::make_system(p), std::move(clfs), std::move(cbfs), ex::make_limits(),
                           settings, x_nom);
  return controller_parts(std::move(ctrl), std::move(names));
}

sim::OwnedLoopParts build_adaptive_cruise(ModelContext& ctx) {
  namespace acc = models::adaptive_cruise;
  acc::Parameters p;
  TableReader& t = ctx.model;
  p.m = t.number("mass", p.m, Check::Positive);
  p.f0 = t.number("f0", p.f0, Check::NonNegative);
  p.f1 = t.number("f1", p.f1, Check::NonNegative);
  p.f2 = t.number("f2", p.f2, Check::NonNegative);
  p.v0 = t.number("lead_speed", p.v0, Check::NonNegative);
  p.vd = t.number("desired_speed", p.vd, Check::NonNegative);
  p.g = t.number("gravity", p.g, Check::Positive);
  p.ca = t.number("accel_limit", p.ca, Check::Positive);
  p.cd = t.number("brake_limit", p.cd, Check::Positive);
  p.T_h = t.number("headway_time", p.T_h, Check::Positive);
  p.d_min = t.number("min_gap", p.d_min, Check::NonNegative);
  p.clf_rate = t.number("clf_rate", p.clf_rate, Check::Positive);
  p.cbf_rate = t.number("cbf_rate", p.cbf_rate, Check::Positive);
  p.delta_weight = t.number("delta_weight", p.delta_weight, Check::Positive);
  p.force_unit = t.number("force_unit", p.m * p.g, Check::Positive);
  const std::vector<std::string> which = t.strings("cbfs", {"headway"});
  std::vector<control::CbfSpec> cbfs;
  for (std::size_t i = 0; i < which.size(); ++i) {
    if (which[i] == "headway") {
      cbfs.push_back(acc::headway_cbf(p));
    } else if (which[i] == "gap") {
      cbfs.push_back(acc::gap_cbf(p));
    } else {
      t.fail_entry("cbfs", i, "must be \"headway\" or \"gap\", got \"" + which[i] + "\"");
    }
  }
  std::vector<control::ClfSpec> clfs{acc::make_clf(p)};
  control::ControllerSettings settings = acc::recommended_settings(p);
  read_controller_table(ctx.controller, clfs, cbfs, settings, 1);

  sim::PlantLayout names{{"v", "z"}, {{"v", 0, 1}, {"z", 1, 1}}, {"u"}, {}};
  const Eigen::VectorXd x_nom = nominal_state(ctx.initial, names, acc::x0());
  control::Controller ctrl(acc::make_system(p), std::move(clfs), std::move(cbfs),
                           acc::make_limits(p), settings, x_nom);
  return controller_parts(std::move(ctrl), std::move(names));
}

}  // namespace

void register_builtin_models() {
  register_model("example1", build_example1);
  register_model("adaptive_cruise", build_adaptive_cruise);
  register_model("rocket6dof", read_rocket6dof,  // src/io/scenario_rocket6dof.cpp
                 static_cast<sim::OwnedLoopParts (*)(const std::any&)>(build_rocket6dof));
}

}  // namespace hoclbf::io
