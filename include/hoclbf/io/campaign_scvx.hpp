// hoclbf::io — SCvx in rocket campaigns (docs/campaigns.md §SCvx): is a landing that satisfies
// every constraint reachable from a run's start (viability, independent of the controller),
// and the SCvx plan flown open loop through the run's true plant.
//
// Usage:
//   const auto& rs = std::any_cast<const hoclbf::io::RocketModelSettings&>(sc.model_settings);
//   hoclbf::scvx::LandingProblem p = hoclbf::io::rocket_scvx_problem(rs, sc.x0);
//   hoclbf::io::ScvxViability v = hoclbf::io::rocket_scvx_viability(p, {});
//   if (v.plan_available()) {
//     hoclbf::sim::InputSequenceLaw plan(v.node_times, v.inputs,
//                                        hoclbf::sim::InputHold::FirstOrder, sc.parts.law.get());
//     ...fly it with sc.parts' plant, events, disturbance and sensing...
//   }
#pragma once

#include <Eigen/Core>
#include <string>

#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::io {

/// The SCvx landing problem of a rocket run: from x0 (the run's TRUE initial state) with the
/// controller's vehicle model (settings.controller.vehicle, i.e. [model] with its glide slope)
/// to the guidance's landing site r_f with the touchdown velocity v_f (inertial, equal to the
/// body frame at the imposed upright final attitude), ω_f = 0; final mass free.
scvx::LandingProblem rocket_scvx_problem(const RocketModelSettings& settings,
                                         const Eigen::VectorXd& x0);

/// A start is viable when SCvx converged, the single-shooting re-integration of its plan from
/// x0 (scvx::reintegrate, 10 samples per interval: the model's true dynamics under the FOH
/// input) meets every constraint of scvx::check_constraints at the K nodes, where SCvx imposes
/// them, to within kViabilityMarginTol, and ends within kViabilityTerminalTol of every imposed
/// final value (position, velocity, attitude, rate). The smallest margin between the nodes is
/// reported too (ScvxViability::worst_margin): the FOH chord of the thrust vector dips below
/// T_min and the position arc crosses the cone wall between nodes by a few 1e-2, an artefact
/// of the K-node plan, not of the start.
/// The margin tolerance: 1e-3 in the model's units (a thousandth of the thrust and length
/// scales, two orders below the landing thresholds) covers the re-integration's drift from
/// the SCvx nodes, the RK4 discretisation error of up to ~1e-2 at t_f.
inline constexpr double kViabilityMarginTol = 1e-3;
/// The terminal tolerance: at most a quarter of every landing threshold of the rocket's rule
/// (5° tilt ≈ 0.044 in ‖Δq‖, rate 0.1, speed 0.3, pad 0.5), so a viable plan lands within
/// every threshold with room to spare.
inline constexpr double kViabilityTerminalTol = 1e-2;

struct ScvxViability {
  scvx::Status status = scvx::Status::Unsolved;
  std::string status_text;  ///< scvx::to_string(status), or "invalid_problem: …"
  int iterations = 0;
  double nu_norm1 = 0.0;  ///< ‖ν‖₁ of the last iterate (scaled units; > nu_tol: not converged)
  bool viable = false;
  /// The trust region of the SCvx whose result this is (scvx::to_string(TrustRegion)).
  std::string method;
  double t_f = 0.0;              ///< σ (NaN without a result)
  double fuel = 0.0;             ///< m(0) − m(t_f) at the last node
  double worst_margin = 0.0;     ///< smallest constraint margin on the dense re-integration
  std::string worst_constraint;  ///< its name ("thrust_min", "glide_slope", …)
  double node_margin = 0.0;      ///< smallest margin of the re-integration at the nodes
  double terminal_error = 0.0;   ///< largest of the re-integration's terminal errors
  double time_s = 0.0;           ///< setup + solve + re-integration (wall)
  Eigen::VectorXd node_times;    ///< t_k = σ τ_k of the plan (K), when converged
  Eigen::MatrixXd inputs;        ///< u_k = (T_B, τ_roll) at the nodes (4 × K), when converged
  bool plan_available() const noexcept { return node_times.size() > 0; }
};

/// Solves the problem with `settings` and checks the result as described above. Never
/// throws: an invalid problem (e.g. m(0) ≤ m_dry) gives status_text "invalid_problem: …"
/// and viable = false.
ScvxViability rocket_scvx_viability(const scvx::LandingProblem& problem,
                                    const scvx::Settings& settings);

/// A campaign's viability check (docs/campaigns.md §SCvx): the fixed-penalty SCvx (at most
/// 15 iterations) with K nodes first and, when it finds no viable plan, SCvx* with the
/// defaults except continuous_time = false. Returns the viable result, else the penalty run's
/// (time_s covers both).
ScvxViability rocket_scvx_viability_either(const scvx::LandingProblem& problem, int K);

}  // namespace hoclbf::io
