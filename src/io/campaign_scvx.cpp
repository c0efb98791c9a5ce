// SCvx viability of a rocket start and its plan (include/hoclbf/io/campaign_scvx.hpp).
#include "hoclbf/io/campaign_scvx.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::io {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

scvx::LandingProblem rocket_scvx_problem(const RocketModelSettings& settings,
                                         const Eigen::VectorXd& x0) {
  using models::Rocket6DoF;
  scvx::LandingProblem p;
  p.name = "campaign_run";
  p.vehicle = settings.controller.vehicle;
  if (x0.size() != scvx::kNx)
    throw std::invalid_argument("rocket_scvx_problem: x0 has " + std::to_string(x0.size()) +
                                " entries, the rocket state " + std::to_string(scvx::kNx));
  p.x_initial = x0;
  const auto& g = settings.controller.guidance;
  p.x_final = Rocket6DoF::make_state(p.vehicle.m_dry, g.r_f, g.v_f,
                                     Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  p.final_fixed.fill(true);
  p.final_fixed[Rocket6DoF::kMass] = false;
  return p;
}

ScvxViability rocket_scvx_viability(const scvx::LandingProblem& problem,
                                    const scvx::Settings& settings) {
  ScvxViability v;
  v.t_f = v.fuel = v.worst_margin = v.node_margin = v.terminal_error = v.nu_norm1 = kNaN;
  const auto start = std::chrono::steady_clock::now();
  const auto finish = [&] {
    v.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return v;
  };
  v.method = std::string(scvx::to_string(settings.trust_region));
  scvx::Solver solver;
  try {
    solver.setup(problem, settings);
  } catch (const std::exception& e) {
    v.status_text = std::string("invalid_problem: ") + e.what();
    return finish();
  }
  const scvx::Result& r = solver.solve();
  v.status = r.status;
  v.status_text = std::string(scvx::to_string(r.status));
  v.iterations = r.iterations;
  v.nu_norm1 = r.nu_norm1;
  if (r.X.cols() == 0) return finish();
  v.t_f = r.sigma;
  v.fuel = problem.x_initial(models::Rocket6DoF::kMass) - r.final_mass();
  if (r.status != scvx::Status::Converged) return finish();
  const scvx::Trajectory dense = scvx::reintegrate(problem, r, 10);
  // Margins of a trajectory's samples, the worst named.
  const auto worst = [&](const scvx::Trajectory& tr, std::string* name) {
    const scvx::ConstraintReport rep = scvx::check_constraints(problem, tr);
    const std::pair<const char*, double> margins[] = {{"mass", rep.mass.value},
                                                      {"glide_slope", rep.glide_slope.value},
                                                      {"rate", rep.rate.value},
                                                      {"thrust_max", rep.thrust_max.value},
                                                      {"thrust_min", rep.thrust_min.value},
                                                      {"gimbal", rep.gimbal.value},
                                                      {"roll_torque", rep.roll_torque.value},
                                                      {"tilt", rep.tilt.value}};
    double w = std::numeric_limits<double>::infinity();
    for (const auto& [n, value] : margins)
      if (!(value >= w)) {  // NaN wins
        w = value;
        if (name != nullptr) *name = n;
      }
    return w;
  };
  v.worst_margin = worst(dense, &v.worst_constraint);
  // The re-integrated (true-dynamics) states at the node times, with the plan's node inputs:
  // where SCvx imposes the constraints.
  scvx::Trajectory at_nodes;
  Eigen::Index count = 0;
  for (Eigen::Index i = 0; i < dense.node.size(); ++i) count += dense.node(i) >= 0 ? 1 : 0;
  at_nodes.t.resize(count);
  at_nodes.x.resize(dense.x.rows(), count);
  at_nodes.u.resize(dense.u.rows(), count);
  at_nodes.node.resize(count);
  for (Eigen::Index i = 0, j = 0; i < dense.node.size(); ++i)
    if (dense.node(i) >= 0) {
      at_nodes.t(j) = dense.t(i);
      at_nodes.x.col(j) = dense.x.col(i);
      at_nodes.u.col(j) = dense.u.col(i);
      at_nodes.node(j++) = dense.node(i);
    }
  v.node_margin = worst(at_nodes, nullptr);
  const scvx::TerminalError te = scvx::terminal_error(problem, dense);
  v.terminal_error = std::max({te.position, te.velocity, te.attitude, te.rate});
  if (std::isnan(te.position + te.velocity + te.attitude + te.rate)) v.terminal_error = kNaN;
  v.viable = v.node_margin >= -kViabilityMarginTol && v.terminal_error <= kViabilityTerminalTol;
  const scvx::Trajectory nodes = scvx::node_trajectory(r);
  v.node_times = nodes.t;
  v.inputs = r.U;
  return finish();
}

ScvxViability rocket_scvx_viability_either(const scvx::LandingProblem& problem, int K) {
  scvx::Settings penalty;
  penalty.K = K;
  // The fixed-penalty SCvx first (docs/scvx.md §3): its plans keep every constraint between
  // the nodes, which the stationary SCvx* plans (§3.2, riding ‖ω‖ = ω_max at the nodes only)
  // do not when flown open loop, and it takes a quarter of SCvx*'s time per start.
  penalty.trust_region = scvx::TrustRegion::Penalty;
  penalty.max_iterations = 15;
  ScvxViability v = rocket_scvx_viability(problem, penalty);
  if (v.viable) return v;
  // A failed penalty run is no proof that no landing exists: the start is viable when either
  // method finds one (the check is at the nodes, where both impose the constraints).
  scvx::Settings stationary;
  stationary.K = K;
  stationary.continuous_time = false;  // viability is decided at the nodes (above)
  ScvxViability retry = rocket_scvx_viability(problem, stationary);
  retry.time_s += v.time_s;
  if (retry.viable) return retry;
  v.time_s = retry.time_s;
  return v;
}

}  // namespace hoclbf::io
