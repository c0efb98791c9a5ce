// SCvx scenario files (include/hoclbf/io/scvx_scenario.hpp; schema: docs/scvx.md §8).
#include "hoclbf/io/scvx_scenario.hpp"

#include <toml++/toml.h>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hoclbf/io/input_file.hpp"
#include "hoclbf/io/output_folder.hpp"
#include "hoclbf/io/rocket_vehicle.hpp"

namespace hoclbf::io {

namespace {

using models::Rocket6DoF;

constexpr double kDeg = std::numbers::pi / 180.0;

void read_state(TableReader& t, scvx::StateVector& x, std::array<bool, scvx::kNx>* fixed,
                bool with_mass) {
  auto group = [&](const char* key, int offset, int size) {
    if (!t.has(key)) return;
    x.segment(offset, size) = t.vector(key, size);
    if (fixed)
      for (int i = offset; i < offset + size; ++i) (*fixed)[static_cast<std::size_t>(i)] = true;
  };
  if (with_mass) group("mass", Rocket6DoF::kMass, 1);
  group("position", Rocket6DoF::kPosition, 3);
  group("velocity", Rocket6DoF::kVelocity, 3);  // body frame, as the model's state
  group("attitude", Rocket6DoF::kAttitude, 4);
  if (t.has("attitude")) {  // as a rocket scenario's [initial] q (kQuaternionNormTolerance)
    const double norm = x.segment<4>(Rocket6DoF::kAttitude).norm();
    t.require(std::abs(norm - 1.0) <= kQuaternionNormTolerance, "attitude",
              "must be a unit quaternion (norm within " + format_number(kQuaternionNormTolerance) +
                  " of 1), got norm " + format_number(norm));
    x.segment<4>(Rocket6DoF::kAttitude) /= norm;
  }
  group("rate", Rocket6DoF::kRate, 3);
  t.finish();
}

void read_settings(TableReader& t, scvx::Settings& s, scvx::LandingProblem& p, int& samples,
                   bool& continuous_time_given) {
  s.K = static_cast<int>(t.integer("K", s.K, 3, kMaxScvxNodes));
  const std::string obj = t.choice("objective", {"time", "fuel"},
                                   s.objective == scvx::Objective::MinimumTime ? "time" : "fuel");
  s.objective = obj == "time" ? scvx::Objective::MinimumTime : scvx::Objective::MinimumFuel;
  p.t_f_guess = t.number("t_f_guess", p.t_f_guess, Check::Positive);
  s.w_time = t.number("w_time", s.w_time, Check::NonNegative);
  s.w_fuel = t.number("w_fuel", s.w_fuel, Check::NonNegative);
  s.w_virtual = t.number("w_virtual", s.w_virtual, Check::Positive);
  s.w_trust = t.number("w_trust", s.w_trust, Check::Positive);
  s.w_trust_sigma = t.number("w_trust_sigma", s.w_trust_sigma, Check::Positive);
  s.w_roll_torque = t.number("w_roll_torque", s.w_roll_torque, Check::NonNegative);
  s.nu_tol = t.number("nu_tol", s.nu_tol, Check::Positive);
  s.delta_tol = t.number("delta_tol", s.delta_tol, Check::Positive);
  constexpr scvx::TrustRegion kRules[] = {scvx::TrustRegion::Penalty, scvx::TrustRegion::Adaptive,
                                          scvx::TrustRegion::AdaptiveRadius,
                                          scvx::TrustRegion::AugmentedLagrangian};
  const std::string tr = t.choice("trust_region",
                                  {scvx::to_string(kRules[0]), scvx::to_string(kRules[1]),
                                   scvx::to_string(kRules[2]), scvx::to_string(kRules[3])},
                                  std::string(scvx::to_string(s.trust_region)));
  for (const scvx::TrustRegion rule : kRules)
    if (tr == scvx::to_string(rule)) s.trust_region = rule;
  s.rho0 = t.number("rho0", s.rho0);
  s.rho1 = t.number("rho1", s.rho1);
  s.rho2 = t.number("rho2", s.rho2);
  s.tr_shrink = t.number("tr_shrink", s.tr_shrink, Check::Positive);
  s.tr_grow = t.number("tr_grow", s.tr_grow, Check::Positive);
  s.tr_radius0 = t.number("tr_radius0", s.tr_radius0, Check::Positive);
  s.tr_radius_min = t.number("tr_radius_min", s.tr_radius_min, Check::Positive);
  s.tr_radius_max = t.number("tr_radius_max", s.tr_radius_max, Check::Positive);
  s.cost_tol = t.number("cost_tol", s.cost_tol, Check::Positive);
  s.al_w0 = t.number("al_w0", s.al_w0, Check::Positive);
  s.al_beta = t.number("al_beta", s.al_beta, Check::Positive);
  s.al_w_max = t.number("al_w_max", s.al_w_max, Check::Positive);
  s.al_gamma = t.number("al_gamma", s.al_gamma, Check::Positive);
  s.opt_tol = t.number("opt_tol", s.opt_tol, Check::Positive);
  s.feas_tol = t.number("feas_tol", s.feas_tol, Check::Positive);
  continuous_time_given = t.has("continuous_time");
  s.continuous_time = t.boolean("continuous_time", default_continuous_time(s.objective));
  s.polish_feas_tol = t.number("polish_feas_tol", s.polish_feas_tol, Check::Positive);
  s.path_tol = t.number("path_tol", s.path_tol, Check::Positive);
  s.terminal_tol = t.number("terminal_tol", s.terminal_tol, Check::Positive);
  s.path_margin = t.number("path_margin", s.path_margin, Check::NonNegative);
  s.max_path_rounds = static_cast<int>(t.integer("max_path_rounds", s.max_path_rounds, 0, 1000));
  s.max_polish_iterations = static_cast<int>(
      t.integer("max_polish_iterations", s.max_polish_iterations, 1, kMaxScvxIterations));
  s.path_check_samples =
      static_cast<int>(t.integer("path_check_samples", s.path_check_samples, 1, kMaxRk4Substeps));
  s.max_iterations =
      static_cast<int>(t.integer("max_iterations", s.max_iterations, 1, kMaxScvxIterations));
  s.rk4_substeps = static_cast<int>(t.integer("rk4_substeps", s.rk4_substeps, 1, kMaxRk4Substeps));
  s.sigma_min = t.number("sigma_min", s.sigma_min, Check::Positive);
  s.sigma_max = t.number("sigma_max", s.sigma_max, Check::Positive);
  s.scale_trust_region = t.boolean("scale_trust_region", s.scale_trust_region);
  s.velocity_frame = t.choice("velocity_frame", {"inertial", "body"}, "inertial") == "inertial"
                         ? scvx::VelocityFrame::Inertial
                         : scvx::VelocityFrame::Body;
  samples = static_cast<int>(t.integer("samples_per_interval", samples, 1, kMaxRk4Substeps));
  // Final conditions (docs/scvx.md §1): SCpp poses free yaw and zero lateral thrust.
  p.final_yaw_free =
      t.choice("final_yaw", {"fixed", "free"}, p.final_yaw_free ? "free" : "fixed") == "free";
  p.final_lateral_thrust_zero = t.choice("final_lateral_thrust", {"free", "zero"},
                                         p.final_lateral_thrust_zero ? "zero" : "free") == "zero";
  t.finish();
}

// scvx::validate's message names a field of LandingProblem or Settings ("Settings.rho2 = 0.9:
// must be …", "LandingProblem.x_initial(0) (mass) = -2: …"): reported at the key of the file
// that sets it (the table's line when the file leaves it at the case's value).
[[noreturn]] void fail_at_field(const std::string& msg, TableReader& vehicle, TableReader& initial,
                                TableReader& target, TableReader& settings) {
  const auto starts = [&](std::string_view prefix) { return msg.rfind(prefix, 0) == 0; };
  const auto at = [&](TableReader& t, const std::string& key) {
    if (t.has(key)) t.fail(key, msg);
    t.fail_table(msg);
  };
  if (starts("Settings.")) {
    const std::size_t end = msg.find_first_of(" =:", 9);
    at(settings, msg.substr(9, end == std::string::npos ? end : end - 9));
  }
  const bool initial_state = starts("LandingProblem.x_initial(");
  if (initial_state || starts("LandingProblem.x_final(")) {
    const std::size_t open = msg.find('(');
    const int i = std::atoi(msg.c_str() + open + 1);
    const char* group = i == Rocket6DoF::kMass      ? "mass"
                        : i < Rocket6DoF::kVelocity ? "position"
                        : i < Rocket6DoF::kAttitude ? "velocity"
                        : i < Rocket6DoF::kRate     ? "attitude"
                                                    : "rate";
    at(initial_state ? initial : target, group);
  }
  if (starts("LandingProblem.t_f_guess")) at(settings, "t_f_guess");
  if (starts("LandingProblem.final_fixed")) target.fail_table(msg);
  if (starts("LandingProblem.tilt_max")) at(vehicle, "tilt_max_deg");
  if (starts("LandingProblem.final_yaw_free")) at(settings, "final_yaw");
  vehicle.fail_table(msg);
}

}  // namespace

bool default_continuous_time(scvx::Objective objective) noexcept {
  return objective == scvx::Objective::MinimumTime;
}

ScvxScenario builtin_scvx_scenario(std::string_view case_name) {
  ScvxScenario sc;
  if (case_name == "szmuk")
    sc.problem = scvx::szmuk_case();
  else if (case_name == "paper60")
    sc.problem = scvx::paper60_case();
  else
    throw std::invalid_argument("the SCvx case must be \"szmuk\" or \"paper60\", got \"" +
                                std::string(case_name) + "\"");
  sc.base_case = std::string(case_name);
  sc.settings.continuous_time = default_continuous_time(sc.settings.objective);
  sc.out_dir = "results/scvx_" + sc.problem.name;
  return sc;
}

ScvxScenario parse_scvx_scenario(std::string_view text, const std::string& file) {
  if (std::string e = toml_key_depth_error(text, file); !e.empty()) throw ScenarioError(e);
  toml::table doc;
  try {
    doc = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(file + ":" + std::to_string(e.source().begin.line) + ":" +
                        std::to_string(e.source().begin.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
  TableReader root(&doc, "", file);
  TableReader meta = root.table("scenario");
  ScvxScenario sc = builtin_scvx_scenario(meta.choice("case", {"szmuk", "paper60"}, "szmuk"));
  sc.file = file;
  scvx::LandingProblem& p = sc.problem;
  p.name = meta.string("name", sc.base_case);
  // The name makes the default output folder results/scvx_<name>: one plain component.
  if (const std::string e = output_name_error(p.name); !e.empty())
    meta.fail("name", e + ", got \"" + p.name + "\"");
  sc.description = meta.string("description", "");
  meta.finish();

  TableReader vehicle = root.table("vehicle");
  p.vehicle = read_rocket_vehicle(vehicle, p.vehicle);
  p.tilt_max = kDeg * vehicle.number_in("tilt_max_deg", p.tilt_max / kDeg, 1e-6, 180.0);
  vehicle.finish();

  p.x_initial(Rocket6DoF::kMass) = p.vehicle.m_wet;
  TableReader initial = root.table("initial");
  read_state(initial, p.x_initial, nullptr, true);
  TableReader target = root.table("target");
  if (target.present()) {
    // A [target] table lists exactly the imposed final entries.
    p.final_fixed.fill(false);
    read_state(target, p.x_final, &p.final_fixed, false);
  }
  TableReader settings = root.table("scvx");
  read_settings(settings, sc.settings, p, sc.samples_per_interval, sc.continuous_time_given);
  TableReader out = root.table("output");
  sc.out_dir = out.string("dir", "results/scvx_" + p.name);
  out.finish();
  root.finish();
  try {
    scvx::validate(p);
    scvx::validate(sc.settings);
  } catch (const std::invalid_argument& e) {
    fail_at_field(e.what(), vehicle, initial, target, settings);
  }
  return sc;
}

ScvxScenario load_scvx_scenario(const std::filesystem::path& file) {
  std::string text;
  try {
    text = read_input_file(file, "scenario", kMaxTomlFileBytes);
  } catch (const InputFileError& e) {
    throw ScenarioError(e.what());
  }
  return parse_scvx_scenario(text, file.string());
}

}  // namespace hoclbf::io
