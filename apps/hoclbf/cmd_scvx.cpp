// `hoclbf scvx [SCENARIO.toml | --case szmuk|paper60] --out DIR [--force]`: the successive-
// convexification baseline (docs/scvx.md). Prints one progress line per iteration, then
// writes DIR/nodes.csv, DIR/trajectory.csv (dense re-integration) and DIR/summary.json.
//
// The scenario file (docs/scvx.md §8) is read by io::load_scvx_scenario (errors
// "FILE:LINE: key message", unknown keys rejected); this file only maps the command line.
//
// Exit codes: 0 converged, 1 bad input, 4 not converged (max_iterations, socp_failed,
// discretisation_failed, path_violation, terminal_miss).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>

#include "command_registry.hpp"
#include "hoclbf/io/conic_json.hpp"
#include "hoclbf/io/scvx_output.hpp"
#include "hoclbf/io/scvx_scenario.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf;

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
  bool force = false;
};

int run_scvx(const ScvxOptions& o) {
  if (!o.scenario.empty() && !o.case_name.empty())
    throw std::invalid_argument("give either SCENARIO.toml or --case, not both");
  io::ScvxScenario run =
      !o.scenario.empty() ? io::load_scvx_scenario(o.scenario)
                          : io::builtin_scvx_scenario(o.case_name.empty() ? "szmuk" : o.case_name);
  if (!o.out.empty()) run.out_dir = o.out;
  if (!o.objective.empty())
    run.settings.objective =
        o.objective == "fuel" ? scvx::Objective::MinimumFuel : scvx::Objective::MinimumTime;
  if (!run.continuous_time_given)
    run.settings.continuous_time = io::default_continuous_time(run.settings.objective);
  if (o.K > 0) run.settings.K = o.K;
  if (o.max_iterations > 0) run.settings.max_iterations = o.max_iterations;
  if (o.samples > 0) run.samples_per_interval = o.samples;
  // Every output path is checked before the solve, so its result is never lost to a bad path.
  io::check_scvx_output_dir(run.out_dir, o.force);
  if (!o.dump_socp.empty()) {
    std::error_code ec;
    if (std::filesystem::is_directory(o.dump_socp, ec))
      throw std::runtime_error("--dump-socp " + o.dump_socp + ": is a folder, not a file name");
    const std::filesystem::path parent = std::filesystem::path(o.dump_socp).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
      throw std::runtime_error("--dump-socp " + o.dump_socp + ": the folder " + parent.string() +
                               " does not exist");
  }

  scvx::Solver solver;
  // A problem or subproblem the scenario's numbers make invalid: the message names the file.
  const std::string source = !o.scenario.empty() ? o.scenario : "--case " + run.base_case;
  const auto named = [&](const std::exception& e) {
    return std::runtime_error(source + ": scvx: " + e.what());
  };
  try {
    solver.setup(run.problem, run.settings);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw named(e);
  }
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
      if (std::isfinite(i.penalty_weight))  // SCvx*: w, ‖λ‖∞ and whether they were updated
        std::printf("     w %.3g  |lambda|_inf %.3g%s\n", i.penalty_weight, i.multiplier_norm,
                    i.multipliers_updated ? "  (multipliers updated)" : "");
      std::fflush(stdout);
    });
  }
  const scvx::Result* solved = nullptr;
  try {
    solved = &solver.solve();
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw named(e);
  }
  const scvx::Result& r = *solved;
  scvx::Trajectory dense;
  if (r.X.cols() >= 2 && r.sigma > 0.0)
    dense = scvx::reintegrate(run.problem, r, run.samples_per_interval);
  io::write_scvx_outputs(run.out_dir, run.problem, run.settings, r, dense, o.force);
  // The last SOCP as given to the conic solver (a failed one, when the run failed).
  if (!o.dump_socp.empty())
    io::write_conic_problem(o.dump_socp, solver.socp(), run.settings.socp,
                            run.problem.name + "_iteration_" + std::to_string(r.iterations));
  if (!o.quiet) {
    std::printf(
        "status %s after %d iterations (%d rejected): t_f %.6f, final mass %.6f, defect %.3e\n",
        std::string(scvx::to_string(r.status)).c_str(), r.iterations, r.rejected_steps, r.sigma,
        r.final_mass(), r.defect);
    if (r.path_check.finite) {
      const scvx::PathCheck& c = r.path_check;
      std::printf(
          "between nodes (%d tightening rounds, %d polish iterations): largest violation rate "
          "%.1e, glide slope %.1e, tilt %.1e, T_min %.1e, T_max %.1e, gimbal %.1e, mass %.1e, "
          "roll torque %.1e; miss at t_f r %.1e, v %.1e\n",
          r.path_rounds, r.polish_iterations, c.rate, c.glide_slope, c.tilt, c.thrust_min,
          c.thrust_max, c.gimbal, c.mass, c.roll_torque, c.terminal.position, c.terminal.velocity);
    }
    if (dense.t.size() > 0) {
      const scvx::ConstraintReport cr = scvx::check_constraints(run.problem, dense);
      const scvx::TerminalError te = scvx::terminal_error(run.problem, dense);
      std::printf(
          "trajectory.csv (%d samples): worst constraint margin %.1e, miss at t_f r %.1e, "
          "v %.1e\n",
          static_cast<int>(dense.t.size()), cr.worst(), te.position, te.velocity);
    }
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
      sub.add_option("--K", o->K, "override the number of nodes")
          ->check(CLI::Range(3L, hoclbf::io::kMaxScvxNodes));
      sub.add_option("--max-iterations", o->max_iterations, "override the iteration limit")
          ->check(CLI::Range(1, 100000));
      sub.add_option("--samples", o->samples, "dense samples per interval (default 10)")
          ->check(CLI::Range(1, 10000));
      sub.add_option("--dump-socp", o->dump_socp,
                     "write the last SOCP as a conic problem file (docs/conic-json.md)");
      sub.add_flag("-q,--quiet", o->quiet, "no progress lines");
      sub.add_flag("--force", o->force,
                   "replace the output folder even when it holds files `hoclbf scvx` does not "
                   "write (they are removed)");
      sub.footer("Exit codes: 0 converged, 1 bad input, 4 not converged.");
      return [o]() -> int { return run_scvx(*o); };
    }};

}  // namespace
