// The "rocket6dof" scenario files (docs/rocket.md): every tunable of the rocket controller
// read from TOML with the strict TableReader (file:line: key messages).
#include "hoclbf/io/scenario_rocket6dof.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hoclbf/io/rocket_vehicle.hpp"
#include "hoclbf/sim/rocket_system.hpp"

namespace hoclbf::io {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<double> to_std(const Eigen::VectorXd& v) {
  return {v.data(), v.data() + v.size()};
}
Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void read_clf(TableReader parent, std::string_view key, models::RocketClfTuning& c) {
  TableReader t = parent.table(key);
  c.delta_weight = t.number("delta_weight", c.delta_weight, Check::NonNegative);
  c.rate_reward = t.number("rate_reward", c.rate_reward);
  c.rate_min = t.number("rate_min", c.rate_min, Check::Positive);
  c.rate_max = t.number("rate_max", c.rate_max, Check::Positive);
  c.rate_fixed = t.number("rate_fixed", c.rate_fixed, Check::Positive);
  c.gains.kp = t.number("kp", c.gains.kp);
  c.gains.ki = t.number("ki", c.gains.ki);
  c.gains.kd = t.number("kd", c.gains.kd);
  t.finish();
}

void read_cbf(TableReader parent, std::string_view key, models::RocketCbfTuning& c) {
  TableReader t = parent.table(key);
  const int m = static_cast<int>(c.p_min.size());
  c.reward = to_std(t.vector("reward", m, to_eigen(c.reward)));
  c.p_min = to_std(t.vector("p_min", m, to_eigen(c.p_min), Check::Positive));
  c.p_max = to_std(t.vector("p_max", m, to_eigen(c.p_max), Check::Positive));
  c.p_fixed = to_std(t.vector("p_fixed", m, to_eigen(c.p_fixed), Check::Positive));
  t.finish();
}

}  // namespace

models::RocketHoclbfSettings read_rocket_settings(TableReader& model, TableReader& controller) {
  models::RocketHoclbfSettings s;
  s.vehicle = read_rocket_vehicle(model, s.vehicle);

  const std::string mode = controller.choice("mode", {"hoclbf", "base"}, "hoclbf");
  s.mode = mode == "base" ? control::Mode::Base : control::Mode::Hoclbf;
  s.thrust_weight = controller.number("thrust_weight", s.thrust_weight, Check::NonNegative);
  s.tracking_weight = controller.number("tracking_weight", s.tracking_weight, Check::NonNegative);
  s.solver.max_iter = static_cast<int>(controller.integer("solver_max_iter", s.solver.max_iter, 1));
  {
    TableReader g = controller.table("guidance");
    models::RocketGuidance& G = s.guidance;
    G.r_f = g.vector("r_f", 3, G.r_f);
    G.v_f = g.vector("v_f", 3, G.v_f);
    G.k_xy = g.number("k_xy", G.k_xy, Check::NonNegative);
    G.v_xy_max = g.number("v_xy_max", G.v_xy_max, Check::Positive);
    G.k_z = g.number("k_z", G.k_z, Check::NonNegative);
    G.v_z_max = g.number("v_z_max", G.v_z_max, Check::Positive);
    G.descent_cone = g.number("descent_cone", G.descent_cone, Check::NonNegative);
    G.k_v = g.number("k_v", G.k_v, Check::Positive);
    G.a_max = g.number("a_max", G.a_max, Check::Positive);
    G.tilt_max = kDeg * g.number_in("tilt_max_deg", G.tilt_max / kDeg, 0.0, 90.0);
    G.k_q = g.number("k_q", G.k_q, Check::NonNegative);
    G.omega_fraction = g.number_in("omega_fraction", G.omega_fraction, 0.0, 1.0);
    g.finish();
  }
  read_clf(controller, "position", s.position);
  read_clf(controller, "velocity", s.velocity);
  read_clf(controller, "attitude", s.attitude);
  read_clf(controller, "rate", s.rate);
  read_cbf(controller, "dry_mass", s.dry_mass);
  read_cbf(controller, "rate_limit", s.rate_limit);
  read_cbf(controller, "glide_slope", s.glide_slope);
  try {
    models::validate(s);
  } catch (const std::exception& e) {
    controller.fail_table(e.what());
  }
  return s;
}

RocketLanding read_rocket_landing(TableReader& model) {
  RocketLanding L;
  TableReader land = model.table("landing");
  RocketLandingThresholds& th = L.thresholds;
  L.stop_epsilon = land.number("stop_epsilon", L.stop_epsilon, Check::Positive);
  th.pad_radius = land.number("pad_radius", th.pad_radius, Check::Positive);
  th.speed_max = land.number("speed_max", th.speed_max, Check::Positive);
  th.tilt_max = kDeg * land.number("tilt_max_deg", th.tilt_max / kDeg, Check::Positive);
  th.rate_max = land.number("rate_max", th.rate_max, Check::Positive);
  land.finish();
  return L;
}

namespace {

// [initial] of a rocket file: m, q and omega may be left out (wet mass, upright, at rest).
Eigen::VectorXd read_initial(TableReader& init, const models::RocketHoclbfSettings& s) {
  const double m0 = init.number("m", s.vehicle.m_wet, Check::Positive);
  const Eigen::Vector3d r0 = init.vector("r", 3);
  const Eigen::Vector3d v0 = init.vector("v", 3);
  const Eigen::Vector4d q0 = init.vector("q", 4, Eigen::Vector4d(1.0, 0.0, 0.0, 0.0));
  init.require(std::abs(q0.norm() - 1.0) < 1e-9, "q",
               "must be a unit quaternion, got norm " + format_number(q0.norm()));
  const Eigen::Vector3d w0 = init.vector("omega", 3, Eigen::Vector3d::Zero());
  return models::Rocket6DoF::make_state(m0, r0, v0, q0, w0);
}

// [target] r is the stop-rule / distance target of the generic parser; it must be the
// guidance landing site, or the logged distance would measure something else.
void check_target(TableReader& target, const models::RocketHoclbfSettings& s) {
  if (!target.present() || !target.has("r")) return;
  const Eigen::Vector3d r = target.vector("r", 3);
  for (int i = 0; i < 3; ++i) {
    if (r(i) == s.guidance.r_f(i)) continue;
    // Built by appends: GCC 12 reports a false -Wrestrict for `"lit" + std::string&&`.
    std::string msg("[");
    msg += std::to_string(i);
    msg += "] = ";
    msg += format_number(r(i));
    msg += " must equal controller.guidance.r_f[";
    msg += std::to_string(i);
    msg += "] = ";
    msg += format_number(s.guidance.r_f(i));
    target.fail("r", msg);
  }
}

}  // namespace

RocketScenario parse_rocket_scenario(std::string_view text, const std::string& file) {
  toml::table doc;
  try {
    doc = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(file + ":" + std::to_string(e.source().begin.line) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
  TableReader root(&doc, "", file);
  RocketScenario sc;
  sc.file = file;
  TableReader meta = root.table("scenario");
  if (!meta.present()) throw ScenarioError(file + ": missing [scenario] table");
  sc.name = meta.string("name");
  const std::string model_name = meta.string("model");
  meta.require(model_name == "rocket6dof", "model",
               "must be \"rocket6dof\", got \"" + model_name + "\"");
  sc.description = meta.string("description", "");
  meta.finish();

  TableReader model = root.table("model");
  TableReader controller = root.table("controller");
  sc.settings = read_rocket_settings(model, controller);
  const RocketLanding landing = read_rocket_landing(model);
  sc.stop_epsilon = landing.stop_epsilon;
  sc.thresholds = landing.thresholds;
  model.finish();
  controller.finish();

  TableReader init = root.table("initial");
  if (!init.present()) throw ScenarioError(file + ": missing [initial] table");
  sc.x0 = read_initial(init, sc.settings);
  init.finish();
  TableReader target = root.table("target");
  check_target(target, sc.settings);
  target.finish();

  TableReader sim = root.table("simulation");
  sc.dt = sim.number("dt", sc.dt, Check::Positive);
  sc.t_max = sim.number("t_max", sc.t_max, Check::Positive);
  sc.rk4_substeps = static_cast<int>(sim.integer("rk4_substeps", sc.rk4_substeps, 1));
  sc.integrator = sim.choice("integrator", {"dopri5", "rk4"}, "dopri5");
  // The generic closed loop's own settings (docs/scenarios.md): read there, not here.
  for (const char* k :
       {"rtol", "atol", "h_min", "max_substeps", "failure_policy", "fallback_input", "stop_events"})
    sim.mark_used(k);
  sim.finish();
  TableReader out = root.table("output");
  out.mark_used("dir");
  out.finish();
  root.finish();
  return sc;
}

std::unique_ptr<sim::ControlledSystem> build_rocket6dof(ModelContext& ctx) {
  models::RocketHoclbfSettings s = read_rocket_settings(ctx.model, ctx.controller);
  const RocketLanding landing = read_rocket_landing(ctx.model);
  check_target(ctx.target, s);
  // The initial state seeds the relative-degree check; a malformed one is reported by the
  // generic parser afterwards, so fall back to the hover-at-altitude nominal state here.
  Eigen::VectorXd x_nom = models::Rocket6DoF::make_state(
      s.vehicle.m_wet, Eigen::Vector3d(1.0, 1.0, 5.0), Eigen::Vector3d::Zero(),
      Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  if (ctx.initial.present()) {
    try {
      x_nom = read_initial(ctx.initial, s);
    } catch (const ScenarioError&) {
    }
  }
  models::RocketController ctrl(s, x_nom);
  sim::RocketLandingRule rule;
  rule.stop_epsilon = landing.stop_epsilon;
  rule.pad_radius = landing.thresholds.pad_radius;
  rule.speed_max = landing.thresholds.speed_max;
  rule.tilt_max = landing.thresholds.tilt_max;
  rule.rate_max = landing.thresholds.rate_max;
  return std::make_unique<sim::RocketSystem>(std::move(ctrl), rule);
}

RocketRunMetrics rocket_run_metrics(const sim::SignalLayout& layout, const sim::RunLog& log,
                                    const sim::RunSummary& summary,
                                    const sim::LoopSettings& settings) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const sim::StateGroup* gm = layout.group("m");
  const sim::StateGroup* gr = layout.group("r");
  const sim::StateGroup* gv = layout.group("v");
  if (gm == nullptr || gr == nullptr || gv == nullptr || gr->size != 3 || gv->size != 3)
    throw std::invalid_argument("rocket_run_metrics: the layout has no state groups m, r, v");
  RocketRunMetrics out;
  out.outcome = std::string(sim::to_string(summary.outcome));
  out.time_of_flight = summary.final_time;
  const Eigen::VectorXd& xf = summary.final_state;
  out.fuel_used = log.rows > 0 ? log.state(gm->offset, 0) - xf(gm->offset) : 0.0;
  Eigen::Vector3d r_f = Eigen::Vector3d::Zero();
  if (settings.target.size() == xf.size()) r_f = settings.target.segment<3>(gr->offset);
  out.landing_error = (xf.segment<2>(gr->offset) - r_f.head<2>()).norm();
  out.touchdown_speed = xf.segment<3>(gv->offset).norm();
  out.min_glide_margin = nan;
  for (const auto& m : summary.safety) {
    // NaN counts as a violation (a safety function that could not be evaluated).
    if (!(m.at_substeps.value >= 0.0)) out.substep_violation = true;
    if (m.name == "glide_slope")
      out.min_glide_margin = std::min(m.at_steps.value, m.at_substeps.value);
  }
  if (std::isinf(out.min_glide_margin)) out.min_glide_margin = nan;  // never inside the cone
  out.infeasible_steps =
      summary.status_counts[static_cast<std::size_t>(sim::StepStatus::Infeasible)];
  out.first_failure_time = nan;
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    if (sim::is_ok(log.status[static_cast<std::size_t>(k)])) continue;
    if (out.failed_steps == 0) out.first_failure_time = log.time(k);
    ++out.failed_steps;
  }
  out.step_median_us = summary.step_time.median_us;
  out.step_p99_us = summary.step_time.p99_us;
  return out;
}

void register_rocket6dof_model() {
  // find_model() (not register_model's storage) first: it makes the built-ins register, so a
  // later built-in "rocket6dof" cannot collide with this one.
  if (find_model("rocket6dof") == nullptr) register_model("rocket6dof", build_rocket6dof);
}

RocketScenario load_rocket_scenario(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(file.string() + ": cannot open the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_rocket_scenario(text.str(), file.string());
}

}  // namespace hoclbf::io
