// hoclbf::scvx::RocketPlanner — the rocket's navigational planner (docs/rocket.md §3.3): an
// SCvx plan from the current (sensed) state to the pad, re-planned online at a low rate and
// warm-started from the previous plan, as the desired states of the HOCLBF's Planned
// guidance law (models::RocketGuidanceLaw::Planned, scenario key law = "scvx_plan").
//
// Timing model (deterministic): before the step at t (prepare, off the step's critical path)
// a plan is requested every replan_period from the state at t_k; it is computed at once and
// becomes active at t_k + replan_latency, so the tracking law keeps flying the previous plan
// for the latency, as if the planner ran beside the controller. The first plan (from the
// run's first state) is active at once: the pre-flight plan. A re-plan that does not converge
// is dropped (the old plan stays); where no plan covers t the guidance flies its velocity
// field. Every request is recorded (records()) with its wall time.
//
// Usage:
//   auto planner = std::make_shared<hoclbf::scvx::RocketPlanner>(vehicle, r_f, v_f, settings);
//   auto ctrl = hoclbf::models::make_rocket_controller(rocket_settings, x0, planner);
//   // each step: law.prepare(t, x) (→ planner->prepare), then law.control(t, x, …)
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <numbers>
#include <vector>

#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::scvx {

/// Settings of the online planner (defaults and their reasons: docs/rocket.md §3.3).
struct RocketPlannerSettings {
  double replan_period = 0.5;   ///< time between re-plan requests
  double replan_latency = 0.2;  ///< a plan from the state at t_k is active from t_k + latency
  /// No re-plan once the active plan has less than this time left (the terminal phase is the
  /// tracking law's and the terminal gate's).
  double min_horizon = 1.0;
  /// The plan's vehicle has T_max (1 − thrust_margin): the tracking CLFs and the CBFs keep
  /// this share of the thrust to correct disturbances and model errors.
  double thrust_margin = 0.15;
  /// The plan's tilt limit (rad; ≥ π/2: none). A limit the sensed start already exceeds
  /// makes the re-plan infeasible at its first node, so the default imposes none.
  double tilt_max = std::numbers::pi / 2.0;
  double t_f_guess = 5.0;  ///< final-time guess of the pre-flight plan (straight-line guess)
  /// K, objective, trust region, tolerances (K default 20). Node-only (continuous_time
  /// false): the tracking controller keeps the constraints between the plan's nodes, and a
  /// re-plan must end within its latency.
  Settings scvx;
  RocketPlannerSettings() {
    scvx.K = 20;
    scvx.continuous_time = false;
  }
};

/// Throws std::invalid_argument naming the field and value.
void validate(const RocketPlannerSettings& s);

/// One plan: nodes at t0 + sigma τ_k (τ_k = k/(K−1)), states in the model's coordinates
/// (body-frame velocity), inputs u = (T_B, τ_roll), and the inertial samples the tracking law
/// interpolates (first-order hold between nodes, as the plan's input).
struct RocketPlan {
  int id = -1;                         ///< 0 = pre-flight plan, then the re-plan's request index
  double t0 = 0.0;                     ///< time of its first node (the request time)
  double sigma = 0.0;                  ///< its duration
  Eigen::MatrixXd X;                   ///< 14 × K
  Eigen::MatrixXd U;                   ///< 4 × K
  Eigen::MatrixXd r_I, v_I, thrust_I;  ///< 3 × K, inertial
  Eigen::VectorXd m;                   ///< K
  bool valid() const noexcept { return X.cols() >= 2 && sigma > 0.0; }
  double t_end() const noexcept { return t0 + sigma; }
  /// The desired state at t (clamped to [t0, t_end]). Allocation-free.
  void sample(double t, models::RocketPlanSample& out) const noexcept;
};

/// One plan request.
struct RocketReplanRecord {
  int id = 0;
  double t_request = 0.0;
  double t_active = 0.0;  ///< when it takes over (NaN if not converged)
  Status status = Status::Unsolved;
  bool warm = false;  ///< warm-started from the previous plan
  int iterations = 0;
  double sigma = 0.0;   ///< its duration
  double wall_s = 0.0;  ///< setup + solve wall time
};

/// Which plan (or the field, id −1) is in force from time t on.
struct RocketPlanSwitch {
  double t = 0.0;
  int id = -1;
};

class RocketPlanner final : public models::RocketPlanProvider {
 public:
  /// vehicle: the controller's model; r_f, v_f: the guidance's landing site and touchdown
  /// velocity. Throws std::invalid_argument (validate).
  RocketPlanner(const models::Rocket6DoFParameters& vehicle, const Eigen::Vector3d& r_f,
                const Eigen::Vector3d& v_f, const RocketPlannerSettings& settings);

  void reset(const Eigen::VectorXd& x0) noexcept override;
  void prepare(double t, const Eigen::VectorXd& x) noexcept override;
  bool sample(double t, models::RocketPlanSample& out) const noexcept override;

  /// Solves a plan from x at t (warm-started from `guess` when it is valid). The plan is
  /// returned only when SCvx converged (plan.valid()); allocates; never throws.
  RocketPlan plan_from(double t, const Eigen::VectorXd& x, const RocketPlan* guess,
                       RocketReplanRecord& record) noexcept;

  const RocketPlan& active() const noexcept { return active_; }
  const std::vector<RocketReplanRecord>& records() const noexcept { return records_; }
  const std::vector<RocketPlanSwitch>& switches() const noexcept { return switches_; }
  const RocketPlannerSettings& settings() const noexcept { return settings_; }
  /// The landing problem from x (the planner's vehicle: T_max and tilt limited as set).
  LandingProblem problem_from(const Eigen::VectorXd& x, double t_f_guess) const;

 private:
  models::Rocket6DoFParameters vehicle_;
  Eigen::Vector3d r_f_, v_f_;
  RocketPlannerSettings settings_;
  Solver solver_;
  RocketPlan active_, pending_;
  double pending_at_ = 0.0;
  double next_request_ = 0.0;
  bool started_ = false;
  int requests_ = 0;
  std::vector<RocketReplanRecord> records_;
  std::vector<RocketPlanSwitch> switches_;
  void note_in_force(double t);
};

}  // namespace hoclbf::scvx
