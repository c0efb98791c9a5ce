// The "rocket6dof" scenario files (docs/rocket.md): every tunable of the rocket controller
// read from TOML with the strict TableReader (file:line: key messages).
#include "hoclbf/io/scenario_rocket6dof.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hoclbf/io/rocket_vehicle.hpp"
#include "hoclbf/io/scenario_controller.hpp"
#include "hoclbf/models/rocket_landing.hpp"
#include "hoclbf/sim/controller_law.hpp"
#include "hoclbf/sim/plant.hpp"

namespace hoclbf::io {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The CLF and CBF names of the rocket, for the old-grammar check.
constexpr const char* kClfNames[] = {"position", "velocity", "attitude", "rate"};
constexpr const char* kCbfNames[] = {"dry_mass", "rate_limit", "glide_slope"};

// The rocket's own [controller] grammar before it used the generic one: an old key is an
// error that says what to rename it to (the first one in the file, if there are several).
void reject_old_grammar(TableReader& controller) {
  std::string first;  // the old key with the smallest line
  auto consider = [&](const std::string& key) {
    if (controller.has(key) && (first.empty() || controller.line(key) < controller.line(first)))
      first = key;
  };
  for (const char* name : kClfNames) consider(name);
  for (const char* name : kCbfNames) consider(name);
  consider("solver_max_iter");
  if (first.empty()) return;
  if (first == "solver_max_iter")
    controller.fail(first, "is the old rocket grammar: rename it to [controller.solver] max_iter");
  const bool clf =
      std::find(std::begin(kClfNames), std::end(kClfNames), first) != std::end(kClfNames);
  TableReader t = controller.table(first);
  t.fail_table("is the old rocket grammar: rename it to [controller." +
               std::string(clf ? "clf." : "cbf.") + first + "]");
}

models::RocketClfTuning& clf_tuning(models::RocketHoclbfSettings& s, const std::string& name) {
  if (name == "position") return s.position;
  if (name == "velocity") return s.velocity;
  if (name == "attitude") return s.attitude;
  return s.rate;
}

models::RocketCbfTuning& cbf_tuning(models::RocketHoclbfSettings& s, const std::string& name) {
  if (name == "dry_mass") return s.dry_mass;
  if (name == "rate_limit") return s.rate_limit;
  return s.glide_slope;
}

// A CBF setting as m per-coefficient values (a scalar applies to every coefficient).
std::vector<double> per_coefficient(double scalar, const std::vector<double>& per_k, int m) {
  if (!per_k.empty()) return per_k;
  return std::vector<double>(static_cast<std::size_t>(m), scalar);
}

// [controller.clf.<name>] and [controller.cbf.<name>] through the generic readers: the
// rocket's specs (from the defaults in s) are overridden by the file, then copied back.
void read_rocket_clf_cbf_tables(TableReader& controller, models::RocketHoclbfSettings& s) {
  std::vector<control::ClfSpec> clfs = models::rocket_clfs(s);
  read_clf_tables(controller, clfs);
  for (const control::ClfSpec& spec : clfs) {
    models::RocketClfTuning& t = clf_tuning(s, spec.name);
    t.relaxed = spec.relaxed;
    t.delta_weight = spec.delta_weight;
    t.rate_reward = spec.hoclbf.rate_reward;
    t.rate_min = spec.hoclbf.rate_min;
    t.rate_max = spec.hoclbf.rate_max;
    t.rate_fixed = spec.base.rate_fixed;
    t.scale = spec.scale;
    t.gains = spec.gains;
  }

  std::vector<control::CbfSpec> cbfs = models::rocket_cbfs(s);
  // γ = 90° has no glide-slope CBF, but its tuning stays a setting of the rocket (a file may
  // keep it while the angle changes), so it is read all the same.
  if (std::none_of(cbfs.begin(), cbfs.end(),
                   [](const auto& c) { return c.name == "glide_slope"; })) {
    models::RocketHoclbfSettings with_cone = s;
    with_cone.vehicle.glide_slope = std::numbers::pi / 4.0;
    for (control::CbfSpec& c : models::rocket_cbfs(with_cone))
      if (c.name == "glide_slope") cbfs.push_back(std::move(c));
  }
  // [controller.cbf.glide_slope] braking / linear_rate: the braking class-K function of the
  // HOCLBF mode (docs/rocket.md §1), read before the coefficients. With it the HOCLBF program
  // has ONE coefficient, so reward, p_min and p_max must be numbers; p_fixed stays the base
  // mode's two (the base controller keeps the paper's linear HOCBF).
  auto glide_keys = [&s](TableReader& t, control::CbfSpec& spec) {
    if (spec.name != "glide_slope") return;
    models::RocketCbfTuning& g = s.glide_slope;
    const bool was_braking = g.braking > 0.0;
    g.braking = t.number("braking", g.braking, Check::NonNegative);
    g.linear_rate = t.number("linear_rate", g.linear_rate, Check::Positive);
    // The second class-K function α₂(ψ₁) = ψ₁ + ψ₁²/ψ_s (docs/rocket.md §1, method.md §3.1).
    g.decay_scale = t.number("decay_scale", g.decay_scale, Check::NonNegative);
    // The robust margin 2‖M r̃‖ ā_d of the HOCLBF row (docs/rocket.md §1, method.md §3.2).
    g.disturbance_accel = t.number("disturbance_accel", g.disturbance_accel, Check::NonNegative);
    const bool braking = g.braking > 0.0;
    if (!braking && t.has("linear_rate")) t.fail("linear_rate", "needs braking > 0");
    if (!braking && t.has("decay_scale")) t.fail("decay_scale", "needs braking > 0");
    if (!braking) return;
    for (const char* key : {"reward", "p_min", "p_max"})
      if (t.is_array(key))
        t.fail(key,
               "must be a number with braking > 0 (the braking HOCBF has one class-K "
               "coefficient)");
    if (was_braking) return;
    // Switched on here: start from the braking form's coefficient (the file's come next).
    const models::RocketCbfTuning& d = models::kGlideSlopeBrakingTuning;
    spec.hoclbf.reward = d.reward[0];
    spec.hoclbf.p_min = d.p_min[0];
    spec.hoclbf.p_max = d.p_max[0];
    spec.hoclbf.reward_k.clear();
    spec.hoclbf.p_min_k.clear();
    spec.hoclbf.p_max_k.clear();
  };
  read_cbf_tables(controller, cbfs, glide_keys);
  for (const control::CbfSpec& spec : cbfs) {
    models::RocketCbfTuning& t = cbf_tuning(s, spec.name);
    const int m = spec.relative_degree;
    const int m_hoclbf = t.braking > 0.0 ? 1 : m;  // the HOCLBF program's coefficients
    t.reward = per_coefficient(spec.hoclbf.reward, spec.hoclbf.reward_k, m_hoclbf);
    t.p_min = per_coefficient(spec.hoclbf.p_min, spec.hoclbf.p_min_k, m_hoclbf);
    t.p_max = per_coefficient(spec.hoclbf.p_max, spec.hoclbf.p_max_k, m_hoclbf);
    t.p_fixed = per_coefficient(spec.base.p_fixed, spec.base.p_fixed_k, m);
  }
}

// models::validate(RocketHoclbfSettings) names the setting it refuses ("rocket settings:
// rate.rate_fixed = 0 must be > 0", "… guidance.omega_fraction = 0 …", "… dry_mass.p_min[0] …"):
// reported at that key of [controller] (at its table's line when the file leaves it at the
// model's default).
[[noreturn]] void fail_rocket_setting(TableReader& controller, const std::string& msg) {
  constexpr std::string_view kPrefix = "rocket settings: ";
  std::string field = msg.rfind(kPrefix, 0) == 0 ? msg.substr(kPrefix.size()) : msg;
  field = field.substr(0, field.find_first_of(" ="));
  field = field.substr(0, field.find('['));
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t dot = field.find('.', start);
    parts.push_back(field.substr(start, dot == std::string::npos ? dot : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  const auto is = [&](const auto& names) {
    return std::find(std::begin(names), std::end(names), parts[0]) != std::end(names);
  };
  if (parts.size() == 2 && (is(kClfNames) || is(kCbfNames)))
    parts.insert(parts.begin(), is(kClfNames) ? "clf" : "cbf");
  if (parts.size() == 2 && parts[0] == "guidance" && parts[1] == "tilt_max")
    parts[1] = "tilt_max_deg";
  if (parts.size() == 2 && parts[0] == "terminal" && parts[1] == "tilt") parts[1] = "tilt_deg";
  // Down the tables of the path while they exist, then the key (or the deepest table).
  TableReader t = controller;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!t.has(parts[i])) t.fail_table(msg);
    t = t.table(parts[i]);
  }
  if (t.has(parts.back())) t.fail(parts.back(), msg);
  t.fail_table(msg);
}

}  // namespace

models::RocketHoclbfSettings read_rocket_settings(TableReader& model, TableReader& controller,
                                                  const models::RocketLandingRule& landing,
                                                  scvx::RocketPlannerSettings* planner) {
  models::RocketHoclbfSettings s;
  // The glide-slope cone meets the ground in a circle of 0.4 × the pad's radius unless the
  // file says otherwise, and never outside the pad (docs/rocket.md §1).
  s.vehicle.glide_slope_ground_radius =
      models::kGlideSlopeGroundRadiusFraction * landing.pad_radius;
  s.vehicle = read_rocket_vehicle(model, s.vehicle);
  // The controller's dry-mass CBF h = m − m_dry is steered by the fuel the thrust burns
  // (ṁ = −α‖T‖): with α = 0 no input appears in it, which the controller would reject as a
  // barrier of no relative degree at the [model] table.
  model.require(s.vehicle.alpha > 0.0, "alpha",
                "must be > 0 for the closed-loop controller (its dry_mass CBF is steered by the "
                "fuel the thrust burns), got " +
                    format_number(s.vehicle.alpha));
  if (!(s.vehicle.glide_slope_ground_radius <= landing.pad_radius))
    model.fail("glide_slope_ground_radius",
               "must be <= [model.landing] pad_radius = " + format_number(landing.pad_radius) +
                   " (the glide-slope cone must meet the ground inside the pad), got " +
                   format_number(s.vehicle.glide_slope_ground_radius));

  reject_old_grammar(controller);
  if (controller.has("input_weight"))
    controller.fail("input_weight",
                    "is not a setting of the rocket: its input weight is thrust_weight "
                    "(H = thrust_weight·I)");
  read_controller_mode(controller, s.mode);
  s.thrust_weight = controller.number("thrust_weight", s.thrust_weight, Check::NonNegative);
  s.roll_torque_weight =
      controller.number("roll_torque_weight", s.roll_torque_weight, Check::Positive);
  s.tracking_weight = controller.number("tracking_weight", s.tracking_weight, Check::NonNegative);
  read_solver_table(controller, s.solver);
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
    const std::string law =
        g.choice("law", {"velocity_field", "zem_zev", "scvx_plan"}, "velocity_field");
    G.law = law == "zem_zev"     ? models::RocketGuidanceLaw::ZemZev
            : law == "scvx_plan" ? models::RocketGuidanceLaw::Planned
                                 : models::RocketGuidanceLaw::VelocityField;
    G.zem_thrust_fraction = g.number_in("thrust_fraction", G.zem_thrust_fraction, 0.0, 1.0);
    G.zem_t_go_min = g.number("t_go_min", G.zem_t_go_min, Check::Positive);
    G.zem_t_go_max = g.number("t_go_max", G.zem_t_go_max, Check::Positive);
    G.plan_k_r = g.number("k_r", G.plan_k_r, Check::NonNegative);
    TableReader plan = g.table("plan");
    if (plan.present() && G.law != models::RocketGuidanceLaw::Planned)
      plan.fail_table("is read with law = \"scvx_plan\" only (law = \"" + law + "\")");
    scvx::RocketPlannerSettings P;
    P.tilt_max = kDeg * plan.number_in("tilt_max_deg", P.tilt_max / kDeg, 0.0, 90.0);
    P.replan_period = plan.number("replan_period", P.replan_period, Check::Positive);
    P.replan_latency = plan.number("replan_latency", P.replan_latency, Check::NonNegative);
    plan.require(P.replan_latency <= P.replan_period, "replan_latency",
                 "must be <= replan_period = " + format_number(P.replan_period) + ", got " +
                     format_number(P.replan_latency));
    P.min_horizon = plan.number("min_horizon", P.min_horizon, Check::NonNegative);
    P.thrust_margin = plan.number_in("thrust_margin", P.thrust_margin, 0.0, 0.9);
    P.t_f_guess = plan.number("t_f_guess", P.t_f_guess, Check::Positive);
    P.scvx.K = static_cast<int>(plan.integer("K", P.scvx.K, 3, 200));
    P.scvx.objective = plan.choice("objective", {"time", "fuel"}, "time") == "time"
                           ? scvx::Objective::MinimumTime
                           : scvx::Objective::MinimumFuel;
    P.scvx.max_iterations =
        static_cast<int>(plan.integer("max_iterations", P.scvx.max_iterations, 1, 1000));
    plan.finish();
    if (planner != nullptr) *planner = P;
    g.finish();
  }
  {
    // The terminal gate waits for a state the landing rule accepts with a factor of 2 to
    // spare, above the arrival sphere, for as long as the guidance's lateral loop needs to
    // shrink a free swing by twice that factor (docs/rocket.md §3, "Terminal gate").
    TableReader t = controller.table("terminal");
    models::RocketTerminalGate& T = s.terminal;
    T.altitude = t.number("altitude", 2.0 * landing.stop_epsilon, Check::NonNegative);
    T.rate = t.number("rate", 0.5 * landing.rate_max, Check::Positive);
    T.tilt = kDeg * t.number_in("tilt_deg", 0.5 * landing.tilt_max / kDeg, 0.0, 90.0);
    T.wait = t.number("wait", 4.0 * std::numbers::ln2 / s.guidance.k_v, Check::NonNegative);
    t.finish();
  }
  {
    TableReader f = controller.table("fallback");
    s.fallback.enabled = f.boolean("enabled", s.fallback.enabled);
    s.fallback.slack_weight = f.number("slack_weight", s.fallback.slack_weight, Check::Positive);
    f.finish();
  }
  read_rocket_clf_cbf_tables(controller, s);
  try {
    models::validate(s);
  } catch (const std::exception& e) {
    fail_rocket_setting(controller, e.what());
  }
  return s;
}

models::RocketLandingRule read_rocket_landing(TableReader& model) {
  models::RocketLandingRule L;
  TableReader land = model.table("landing");
  models::RocketLandingRule& th = L;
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
  Eigen::Vector4d q0 = init.vector("q", 4, Eigen::Vector4d(1.0, 0.0, 0.0, 0.0));
  // As the generic parser reads it (ModelContext::unit_quaternion_groups).
  init.require(std::abs(q0.norm() - 1.0) <= kQuaternionNormTolerance, "q",
               "must be a unit quaternion, got norm " + format_number(q0.norm()));
  q0.normalize();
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

sim::PlantLayout rocket_plant_layout() {
  using R = models::Rocket6DoF;
  sim::PlantLayout L;
  L.state = {"m",   "r.x", "r.y", "r.z", "v.x",     "v.y",     "v.z",
             "q.w", "q.x", "q.y", "q.z", "omega.x", "omega.y", "omega.z"};
  L.state_groups = {{"m", R::kMass, 1},
                    {"r", R::kPosition, 3},
                    {"v", R::kVelocity, 3},
                    {"q", R::kAttitude, 4},
                    {"omega", R::kRate, 3}};
  L.input = {"T.x", "T.y", "T.z", "tau_roll"};
  L.disturbance = {"F.x", "F.y", "F.z", "tau.x", "tau.y", "tau.z"};
  return L;
}

std::unique_ptr<sim::EventRule> rocket_landing_event_rule(const models::RocketLandingRule& rule,
                                                          const Eigen::Vector3d& r_f) {
  models::validate(rule);
  return std::make_unique<sim::FunctionEvents>(
      std::vector<std::string>{"arrival", "ground"},
      [rule, r_f](double, const Eigen::VectorXd& x, Eigen::VectorXd& g) {
        models::rocket_landing_events(rule, r_f, x, g);
      },
      [rule, r_f](int index, double, const Eigen::VectorXd& x) {
        const models::RocketTouchdown td = models::rocket_touchdown(x, r_f);
        const std::string how =
            index == models::kRocketEventArrival
                ? "arrival within stop_epsilon = " + format_number(rule.stop_epsilon)
                : std::string("ground contact");
        if (td.within(rule))
          return sim::EventVerdict{sim::Outcome::Landed,
                                   "landed: " + how + "; " + td.describe(rule)};
        return sim::EventVerdict{
            sim::Outcome::Failed,
            "crashed: " + how + " outside the landing thresholds; " + td.describe(rule)};
      });
}

std::optional<models::RocketMismatch> read_rocket_plant(TableReader& t,
                                                        const models::Rocket6DoFParameters& model) {
  if (!t.present()) return std::nullopt;
  models::RocketMismatch p;
  if (t.has("m_dry")) p.m_dry = t.number("m_dry", Check::Positive);
  p.mass_offset = t.number("mass_offset", 0.0);
  if (t.has("alpha")) p.alpha = t.number("alpha", Check::NonNegative);
  if (t.has("J_diag")) p.J_diag = Eigen::Vector3d(t.vector("J_diag", 3, Check::Positive));
  p.J_scale = t.number("J_scale", 1.0, Check::Positive);
  p.r_T_offset = t.vector("r_T_offset", 3, Eigen::Vector3d::Zero());
  p.thrust_scale = t.number("thrust_scale", 1.0, Check::Positive);
  p.misalignment = kDeg * t.vector("thrust_misalignment_deg", 3, Eigen::Vector3d::Zero());
  p.gimbal_bias = kDeg * t.vector("gimbal_bias_deg", 2, Eigen::Vector2d::Zero());
  const double m_dry = p.m_dry.value_or(model.m_dry);
  t.require(
      p.mass_offset > -m_dry, "mass_offset",
      "must be > -m_dry = " + format_number(-m_dry) + ", got " + format_number(p.mass_offset));
  try {
    (void)models::true_vehicle(model, p);
  } catch (const std::invalid_argument& e) {
    t.fail_table(std::string("gives an invalid vehicle: ") + e.what());
  }
  t.finish();
  return p;
}

std::any read_rocket6dof(ModelContext& ctx) {
  RocketModelSettings out;
  ctx.unit_quaternion_groups = {"q"};
  models::RocketHoclbfSettings& s = out.controller;
  out.landing = read_rocket_landing(ctx.model);
  scvx::RocketPlannerSettings planner;
  s = read_rocket_settings(ctx.model, ctx.controller, out.landing, &planner);
  if (s.guidance.law == models::RocketGuidanceLaw::Planned) out.planner = planner;
  out.plant = read_rocket_plant(ctx.plant, s.vehicle);
  check_target(ctx.target, s);
  // The initial state seeds the relative-degree check; a malformed one is reported by the
  // generic parser afterwards, so fall back to the hover-at-altitude nominal state here.
  out.x_nominal = models::Rocket6DoF::make_state(
      s.vehicle.m_wet, Eigen::Vector3d(1.0, 1.0, 5.0), Eigen::Vector3d::Zero(),
      Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  // A start heavier than the full vehicle: an error at [initial] m (an extreme one would
  // otherwise reach the controller's checks and be reported at [model]).
  if (ctx.initial.present() && ctx.initial.has("m") && !ctx.initial.is_array("m")) {
    const double m0 = ctx.initial.number("m", Check::Positive);
    ctx.initial.require(m0 <= s.vehicle.m_wet, "m",
                        "must be <= [model] m_wet = " + format_number(s.vehicle.m_wet) +
                            " (the vehicle with full tanks), got " + format_number(m0));
  }
  if (ctx.initial.present()) {
    try {
      out.x_nominal = read_initial(ctx.initial, s);
    } catch (const ScenarioError&) {
    }
  }
  return out;
}

sim::OwnedLoopParts build_rocket6dof(const RocketModelSettings& settings) {
  const models::RocketHoclbfSettings& s = settings.controller;
  sim::OwnedLoopParts parts;
  // The plant is the vehicle of [model] (the controller believes the same parameters), or
  // the true vehicle of [plant].
  if (settings.plant)
    parts.plant = std::make_unique<sim::ModelPlant<models::MismatchedRocket>>(
        models::MismatchedRocket(s.vehicle, *settings.plant), rocket_plant_layout(),
        models::Rocket6DoF::kStateDim, models::Rocket6DoF::kInputDim);
  else
    parts.plant = std::make_unique<sim::ModelPlant<models::Rocket6DoF>>(
        models::Rocket6DoF(s.vehicle), rocket_plant_layout(), models::Rocket6DoF::kStateDim,
        models::Rocket6DoF::kInputDim);
  // law = "scvx_plan": this build's own planner, shared by the primary and its fallbacks.
  std::shared_ptr<scvx::RocketPlanner> planner;
  if (s.guidance.law == models::RocketGuidanceLaw::Planned)
    planner = std::make_shared<scvx::RocketPlanner>(
        s.vehicle, s.guidance.r_f, s.guidance.v_f,
        settings.planner.value_or(scvx::RocketPlannerSettings{}));
  parts.law = std::make_unique<sim::ControllerLaw>(
      models::make_rocket_controller(s, settings.x_nominal, planner),
      models::make_rocket_fallbacks(s, settings.x_nominal, planner));
  parts.events = rocket_landing_event_rule(settings.landing, s.guidance.r_f);
  return parts;
}

sim::OwnedLoopParts build_rocket6dof(const std::any& settings) {
  return build_rocket6dof(std::any_cast<const RocketModelSettings&>(settings));
}

const scvx::RocketPlanner* rocket_planner(const sim::ControlLaw& law) noexcept {
  const auto* cl = dynamic_cast<const sim::ControllerLaw*>(&law);
  if (cl == nullptr) return nullptr;
  const models::RocketGuidanceSource* src = models::rocket_guidance_source(cl->controller());
  if (src == nullptr) return nullptr;
  return dynamic_cast<const scvx::RocketPlanner*>(src->plan());
}

nlohmann::json rocket_plan_json(const scvx::RocketPlanner& planner) {
  using nlohmann::json;
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json replans = json::array();
  std::vector<double> replan_wall;
  for (const scvx::RocketReplanRecord& r : planner.records()) {
    replans.push_back({{"id", r.id},
                       {"t_request", r.t_request},
                       {"t_active", num(r.t_active)},
                       {"status", std::string(scvx::to_string(r.status))},
                       {"warm", r.warm},
                       {"iterations", r.iterations},
                       {"duration", num(r.sigma)},
                       {"wall_s", r.wall_s}});
    if (r.id > 0) replan_wall.push_back(r.wall_s);
  }
  json switches = json::array();
  for (const scvx::RocketPlanSwitch& s : planner.switches())
    switches.push_back({{"t", s.t}, {"plan", s.id}});
  // Nearest-rank quantiles of the re-plans (the pre-flight plan, cold, apart).
  auto quantile = [&](double q) -> json {
    if (replan_wall.empty()) return nullptr;
    std::vector<double> v = replan_wall;
    std::sort(v.begin(), v.end());
    const auto i = static_cast<std::size_t>(std::min<double>(
        static_cast<double>(v.size() - 1), std::ceil(q * static_cast<double>(v.size())) - 1.0));
    return v[i];
  };
  const auto& rec = planner.records();
  return {{"replans", replans},
          {"switches", switches},
          {"preflight_wall_s", rec.empty() ? json(nullptr) : json(rec.front().wall_s)},
          {"replan_wall_s_median", quantile(0.5)},
          {"replan_wall_s_p99", quantile(0.99)},
          {"replan_count", replan_wall.size()}};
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
  out.fallback_steps = summary.fallback_steps;
  out.max_slack = summary.max_slack;
  return out;
}

std::vector<RocketMissedThreshold> rocket_missed_thresholds(const models::RocketTouchdown& td,
                                                            const models::RocketLandingRule& rule) {
  std::vector<RocketMissedThreshold> out;
  auto check = [&](const char* name, double value, double limit) {
    // The negated test also reports a NaN figure as missed.
    if (!(value <= limit)) out.push_back({name, value, limit, value - limit});
  };
  check("pad_radius", td.lateral, rule.pad_radius);
  check("speed_max", td.speed, rule.speed_max);
  check("tilt_max_deg", td.tilt / kDeg, rule.tilt_max / kDeg);
  check("rate_max", td.rate, rule.rate_max);
  return out;
}

nlohmann::json rocket_summary_json(const RocketModelSettings& settings, const Eigen::VectorXd& x0,
                                   const sim::SignalLayout& layout, const sim::RunLog& log,
                                   const sim::RunSummary& summary,
                                   const sim::LoopSettings& loop_settings) {
  using nlohmann::json;
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const RocketRunMetrics m = rocket_run_metrics(layout, log, summary, loop_settings);
  const models::RocketTouchdown td =
      models::rocket_touchdown(summary.final_state, settings.controller.guidance.r_f);
  json missed = json::object();
  for (const RocketMissedThreshold& t : rocket_missed_thresholds(td, settings.landing))
    missed[t.name] = {{"value", num(t.value)}, {"limit", t.limit}, {"excess", num(t.excess)}};
  const models::RocketViability v = models::rocket_viability(settings.controller.vehicle, x0);
  json viability = nullptr;
  if (v.checked)
    viability = {{"viable", v.viable()},
                 {"margin", num(v.margin)},
                 {"wall_distance", num(v.wall_distance)},
                 {"closing_speed", num(v.closing_speed)},
                 {"braking", num(v.braking)},
                 {"time_to_wall", num(v.time_to_wall)},
                 {"time_to_stop", num(v.time_to_stop)}};
  return {{"fuel_used", num(m.fuel_used)},
          {"landing_error", num(m.landing_error)},
          {"touchdown_speed", num(m.touchdown_speed)},
          {"touchdown",
           {{"lateral", num(td.lateral)},
            {"speed", num(td.speed)},
            {"tilt_deg", num(td.tilt / kDeg)},
            {"rate", num(td.rate)}}},
          {"missed_thresholds", missed},
          {"min_glide_margin", num(m.min_glide_margin)},
          {"fallback_steps", m.fallback_steps},
          {"max_slack", num(m.max_slack)},
          {"viability", viability}};
}

void register_rocket6dof_model() {
  // find_model() (not register_model's storage) first: it makes the built-ins register, so a
  // later built-in "rocket6dof" cannot collide with this one.
  if (find_model("rocket6dof") == nullptr)
    register_model("rocket6dof", read_rocket6dof,
                   static_cast<sim::OwnedLoopParts (*)(const std::any&)>(build_rocket6dof));
}

}  // namespace hoclbf::io
