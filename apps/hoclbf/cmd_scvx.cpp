// `hoclbf scvx [SCENARIO.toml | --case szmuk|paper60] --out DIR`: the successive-
// convexification baseline (docs/scvx.md). Prints one progress line per iteration, then
// writes DIR/nodes.csv, DIR/trajectory.csv (dense re-integration) and DIR/summary.json.
//
// The scenario file has its own small schema (docs/scvx.md §8): [scenario] name and base
// case, [vehicle], [initial], [target], [scvx], [output]. It is read here with the strict
// io::TableReader (errors "FILE:LINE: key message", unknown keys rejected), not by
// io::load_scenario: that loader rejects tables it does not know and has no rocket model
// registered yet.
//
// Exit codes: 0 converged, 1 bad input, 4 not converged (max_iterations, socp_failed,
// discretisation_failed).
#include <toml++/toml.h>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "command_registry.hpp"
#include "hoclbf/io/conic_json.hpp"
#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf;
using io::Check;
using io::TableReader;
using models::Rocket6DoF;

constexpr double kDeg = std::numbers::pi / 180.0;

struct ScvxOptions {
  std::string scenario;
  std::string case_name;
  std::string out;
  std::string objective;
  std::string dump_socp;
  int K = 0;
  int max_iterations = 0;
  int samples = 0;
  bool quiet = false;
};

struct ScvxRun {
  scvx::LandingProblem problem;
  scvx::Settings settings;
  std::string out_dir;
  int samples_per_interval = 10;
};

scvx::LandingProblem base_case(const std::string& name) {
  if (name == "szmuk") return scvx::szmuk_case();
  if (name == "paper60") return scvx::paper60_case();
  throw std::invalid_argument("--case must be szmuk or paper60, got \"" + name + "\"");
}

double angle_deg(TableReader& t, const char* key, double fallback_rad, double lo, double hi) {
  return t.number_in(key, fallback_rad / kDeg, lo, hi) * kDeg;
}

void read_vehicle(TableReader t, models::Rocket6DoFParameters& v, scvx::LandingProblem& p) {
  v.g_I = t.vector("g_I", 3, v.g_I);
  v.alpha = t.number("alpha", v.alpha, Check::NonNegative);
  v.m_dry = t.number("m_dry", v.m_dry, Check::Positive);
  v.m_wet = t.number("m_wet", v.m_wet, Check::Positive);
  const Eigen::Vector3d J_diag = t.vector("J_diag", 3, v.J.diagonal(), Check::Positive);
  v.J = J_diag.asDiagonal();
  v.r_T = t.vector("r_T", 3, v.r_T);
  v.T_min = t.number("T_min", v.T_min, Check::NonNegative);
  v.T_max = t.number("T_max", v.T_max, Check::Positive);
  v.gimbal_max = angle_deg(t, "gimbal_max_deg", v.gimbal_max, 1e-6, 89.999);
  v.omega_max = t.number("omega_max_deg", v.omega_max / kDeg, Check::Positive) * kDeg;
  v.glide_slope = angle_deg(t, "glide_slope_deg", v.glide_slope, 1e-6, 90.0);
  p.tilt_max = angle_deg(t, "tilt_max_deg", p.tilt_max, 1e-6, 180.0);
  t.finish();
}

void read_state(TableReader t, Eigen::Matrix<double, 14, 1>& x, std::array<bool, 14>* fixed,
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
  group("rate", Rocket6DoF::kRate, 3);
  t.finish();
}

void read_scvx(TableReader t, scvx::Settings& s, scvx::LandingProblem& p, int& samples) {
  s.K = static_cast<int>(t.integer("K", s.K, 3));
  const std::string obj = t.choice("objective", {"time", "fuel"},
                                   s.objective == scvx::Objective::MinimumTime ? "time" : "fuel");
  s.objective = obj == "time" ? scvx::Objective::MinimumTime : scvx::Objective::MinimumFuel;
  p.t_f_guess = t.number("t_f_guess", p.t_f_guess, Check::Positive);
  s.w_time = t.number("w_time", s.w_time, Check::NonNegative);
  s.w_fuel = t.number("w_fuel", s.w_fuel, Check::NonNegative);
  s.w_virtual = t.number("w_virtual", s.w_virtual, Check::Positive);
  s.w_trust = t.number("w_trust", s.w_trust, Check::Positive);
  s.w_trust_sigma = t.number("w_trust_sigma", s.w_trust_sigma, Check::Positive);
  s.nu_tol = t.number("nu_tol", s.nu_tol, Check::Positive);
  s.delta_tol = t.number("delta_tol", s.delta_tol, Check::Positive);
  constexpr scvx::TrustRegion kRules[] = {scvx::TrustRegion::Penalty, scvx::TrustRegion::Adaptive,
                                          scvx::TrustRegion::AdaptiveRadius};
  const std::string tr =
      t.choice("trust_region",
               {scvx::to_string(kRules[0]), scvx::to_string(kRules[1]), scvx::to_string(kRules[2])},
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
  s.max_iterations = static_cast<int>(t.integer("max_iterations", s.max_iterations, 1));
  s.rk4_substeps = static_cast<int>(t.integer("rk4_substeps", s.rk4_substeps, 1));
  s.sigma_min = t.number("sigma_min", s.sigma_min, Check::Positive);
  s.sigma_max = t.number("sigma_max", s.sigma_max, Check::Positive);
  s.scale_trust_region = t.boolean("scale_trust_region", s.scale_trust_region);
  s.velocity_frame = t.choice("velocity_frame", {"inertial", "body"}, "inertial") == "inertial"
                         ? scvx::VelocityFrame::Inertial
                         : scvx::VelocityFrame::Body;
  samples = static_cast<int>(t.integer("samples_per_interval", samples, 1));
  t.finish();
}

ScvxRun read_scenario_file(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::ScenarioError(file + ": cannot open the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  toml::table doc;
  try {
    doc = toml::parse(text.str(), file);
  } catch (const toml::parse_error& e) {
    throw io::ScenarioError(file + ":" + std::to_string(e.source().begin.line) +
                            ": TOML syntax error: " + std::string(e.description()));
  }
  TableReader root(&doc, "", file);
  TableReader meta = root.table("scenario");
  const std::string base = meta.choice("case", {"szmuk", "paper60"}, "szmuk");
  ScvxRun run;
  run.problem = base_case(base);
  run.problem.name = meta.string("name", base);
  meta.mark_used("description");
  meta.finish();
  read_vehicle(root.table("vehicle"), run.problem.vehicle, run.problem);
  run.problem.x_initial(Rocket6DoF::kMass) = run.problem.vehicle.m_wet;
  read_state(root.table("initial"), run.problem.x_initial, nullptr, true);
  TableReader target = root.table("target");
  if (target.present()) {
    // A [target] table lists exactly the imposed final entries.
    run.problem.final_fixed.fill(false);
    read_state(target, run.problem.x_final, &run.problem.final_fixed, false);
  }
  read_scvx(root.table("scvx"), run.settings, run.problem, run.samples_per_interval);
  TableReader out = root.table("output");
  run.out_dir = out.string("dir", "results/scvx_" + run.problem.name);
  out.finish();
  root.finish();
  try {
    scvx::validate(run.problem);
    scvx::validate(run.settings);
  } catch (const std::invalid_argument& e) {
    throw io::ScenarioError(file + ": " + e.what());
  }
  return run;
}

int run_scvx(const ScvxOptions& o) {
  if (!o.scenario.empty() && !o.case_name.empty())
    throw std::invalid_argument("give either SCENARIO.toml or --case, not both");
  ScvxRun run;
  if (!o.scenario.empty()) {
    run = read_scenario_file(o.scenario);
  } else {
    run.problem = base_case(o.case_name.empty() ? "szmuk" : o.case_name);
    run.out_dir = "results/scvx_" + run.problem.name;
  }
  if (!o.out.empty()) run.out_dir = o.out;
  if (!o.objective.empty())
    run.settings.objective =
        o.objective == "fuel" ? scvx::Objective::MinimumFuel : scvx::Objective::MinimumTime;
  if (o.K > 0) run.settings.K = o.K;
  if (o.max_iterations > 0) run.settings.max_iterations = o.max_iterations;
  if (o.samples > 0) run.samples_per_interval = o.samples;

  scvx::Solver solver;
  solver.setup(run.problem, run.settings);
  if (!o.quiet) {
    // Adaptive trust region: the radius r of the SOCP, ρ, and whether the step was taken.
    const bool adaptive = run.settings.trust_region != scvx::TrustRegion::Penalty;
    if (adaptive)
      std::printf("%4s %12s %10s %10s %10s %10s %9s %9s %4s %8s %9s %9s\n", "iter", "cost",
                  "|nu|_1", "sum_eta", "sigma", "defect", "radius", "rho", "step", "ipm_it",
                  "socp_ms", "disc_ms");
    else
      std::printf("%4s %12s %10s %10s %10s %10s %8s %9s %9s\n", "iter", "cost", "|nu|_1", "sum_eta",
                  "sigma", "defect", "ipm_it", "socp_ms", "disc_ms");
    solver.set_progress_callback([adaptive](const scvx::IterationInfo& i) {
      if (adaptive)
        std::printf("%4d %12.6f %10.3e %10.3e %10.5f %10.3e %9.3e %9.3f %4s %8d %9.2f %9.2f  %s\n",
                    i.iteration, i.cost, i.nu_norm1, i.trust_sum, i.sigma, i.defect, i.trust_radius,
                    i.rho, i.accepted ? "acc" : "rej", i.socp_iterations, 1e3 * i.socp_time_s,
                    1e3 * i.discretisation_time_s,
                    std::string(conic::to_string(i.socp_status)).c_str());
      else
        std::printf("%4d %12.6f %10.3e %10.3e %10.5f %10.3e %8d %9.2f %9.2f  %s\n", i.iteration,
                    i.cost, i.nu_norm1, i.trust_sum, i.sigma, i.defect, i.socp_iterations,
                    1e3 * i.socp_time_s, 1e3 * i.discretisation_time_s,
                    std::string(conic::to_string(i.socp_status)).c_str());
      std::fflush(stdout);
    });
  }
  const scvx::Result& r = solver.solve();
  scvx::Trajectory dense;
  if (r.X.cols() >= 2 && r.sigma > 0.0)
    dense = scvx::reintegrate(run.problem, r, run.samples_per_interval);
  scvx::write_outputs(run.out_dir, run.problem, run.settings, r, dense);
  // The last SOCP as given to the conic solver (a failed one, when the run failed).
  if (!o.dump_socp.empty())
    io::write_conic_problem(o.dump_socp, solver.socp(), run.settings.socp,
                            run.problem.name + "_iteration_" + std::to_string(r.iterations));
  if (!o.quiet) {
    std::printf(
        "status %s after %d iterations (%d rejected): t_f %.6f, final mass %.6f, defect %.3e\n",
        std::string(scvx::to_string(r.status)).c_str(), r.iterations, r.rejected_steps, r.sigma,
        r.final_mass(), r.defect);
    std::printf("time: total %.1f ms (discretisation %.1f ms, SOCP %.1f ms), setup %.1f ms\n",
                1e3 * r.total_time_s, 1e3 * r.discretisation_time_s, 1e3 * r.socp_time_s,
                1e3 * r.setup_time_s);
    std::printf("wrote %s/{nodes.csv,trajectory.csv,summary.json}\n", run.out_dir.c_str());
  }
  return r.status == scvx::Status::Converged ? 0 : 4;
}

const hoclbf::app::CommandRegistrar registrar{
    "scvx", "Successive-convexification baseline trajectory (docs/scvx.md)", [](CLI::App& sub) {
      auto o = std::make_shared<ScvxOptions>();
      sub.add_option("scenario", o->scenario, "SCVX scenario file (TOML, docs/scvx.md §8)");
      sub.add_option("--case", o->case_name, "built-in case instead of a file")
          ->check(CLI::IsMember({"szmuk", "paper60"}));
      sub.add_option("-o,--out", o->out, "output folder (default: results/scvx_<name>)");
      sub.add_option("--objective", o->objective, "override the objective")
          ->check(CLI::IsMember({"time", "fuel"}));
      sub.add_option("--K", o->K, "override the number of nodes")->check(CLI::Range(3, 10000));
      sub.add_option("--max-iterations", o->max_iterations, "override the iteration limit")
          ->check(CLI::Range(1, 100000));
      sub.add_option("--samples", o->samples, "dense samples per interval (default 10)")
          ->check(CLI::Range(1, 10000));
      sub.add_option("--dump-socp", o->dump_socp,
                     "write the last SOCP as a conic problem file (docs/conic-json.md)");
      sub.add_flag("-q,--quiet", o->quiet, "no progress lines");
      sub.footer("Exit codes: 0 converged, 1 bad input, 4 not converged.");
      return [o]() -> int { return run_scvx(*o); };
    }};

}  // namespace
