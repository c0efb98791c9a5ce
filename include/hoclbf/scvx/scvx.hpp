// hoclbf::scvx — successive convexification (SCvx) baseline: free-final-time 6-DoF powered
// landing as a sequence of sparse SOCPs (Szmuk & Açıkmeşe 2018; docs/method.md §10,
// docs/scvx.md).
//
// Each iteration linearises the rocket (models::Rocket6DoF, same parameters as the
// controller) about the previous iterate, discretises it exactly with first-order-hold
// inputs (discretization.hpp), and solves ONE SOCP with the project's conic solver: virtual
// control ν with an ℓ₁ penalty, a squared per-node trust region ‖[Δx_k; Δu_k]‖² ≤ η_k
// penalised by w_trust Σ η_k, the time-dilation step penalised by w_trust_sigma (Δσ)², and
// the constraints m ≥ m_dry, glide slope, ‖ω‖ ≤ ω_max, ‖T‖ ≤ T_max, gimbal, optional tilt
// and ‖T‖ ≥ T_min linearised about the previous thrust. The SOCP pattern is built once in
// setup(); every iteration only writes new values (update_A / update_b / update_q).
//
// Usage:
//   hoclbf::scvx::LandingProblem prob = hoclbf::scvx::szmuk_case();
//   hoclbf::scvx::Solver solver;
//   solver.setup(prob, {});                        // validates, allocates, builds the SOCP
//   const hoclbf::scvx::Result& r = solver.solve(); // r.status, r.X (14×K), r.U (3×K), r.sigma
//   hoclbf::scvx::Trajectory dense = hoclbf::scvx::reintegrate(prob, r, 10);
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "hoclbf/models/rocket6dof.hpp"
#include "hoclbf/scvx/discretization.hpp"

namespace hoclbf::scvx {

/// The boundary-value problem: vehicle, boundary conditions, and the choices the model
/// parameters do not carry. Defaults (the Szmuk-style case) in szmuk_case().
struct LandingProblem {
  std::string name = "szmuk";
  models::Rocket6DoFParameters vehicle;
  /// x(0) = (m, r_I, v_B, q, ω_B); every entry is imposed.
  StateVector x_initial = StateVector::Zero();
  /// x(t_f); only the entries flagged in final_fixed are imposed (default: all but mass).
  StateVector x_final = StateVector::Zero();
  std::array<bool, kNx> final_fixed{false, true, true, true, true, true, true,
                                    true,  true, true, true, true, true, true};
  /// Tilt of body z from inertial z, ≤ tilt_max as the SOC ‖(q₁, q₂)‖ ≤ √((1 − cos θ)/2);
  /// tilt_max ≥ π/2 adds no constraint (the published "90°, inactive").
  double tilt_max = std::numbers::pi / 2.0;
  double t_f_guess = 3.0;  ///< initial guess of the final time σ
  /// Final conditions of Szmuk & Açıkmeşe 2018 and SCpp (docs/scvx.md §1). Free final yaw:
  /// of the imposed final attitude only q₁ = q₂ = 0 (body z vertical, any rotation about it;
  /// SCpp's choice) — needs an upright x_final attitude and, with the velocity imposed, a
  /// vertical final velocity. Default false: the whole quaternion is imposed.
  bool final_yaw_free = false;
  /// T_x = T_y = 0 at the last node (SCpp's final thrust along the body axis). Default false:
  /// the final thrust is free within its bounds.
  bool final_lateral_thrust_zero = false;
};

/// r₀ = (4, 0, 4), v₀ = (−1, −2, 0), m₀ = 2, upright, ω₀ = 0 → r_f = 0, v_f = (0, 0, −0.1),
/// upright, ω_f = 0; 70° glide slope with its apex at the landing site (the published cone,
/// glide_slope_ground_radius = 0); published nondimensional vehicle (reference-values.md).
LandingProblem szmuk_case();
/// The paper's high-velocity 60° scenario (method.md §9): r₀ = (3, 3, 4), v₀ = (0, 0, −2)
/// (choice: a fast descent that reaches the cone), m₀ = 2, upright, ω₀ = 0 → pad at the
/// origin, v_f = (0, 0, −0.1), upright, ω_f = 0; the rocket scenarios' default glide-slope
/// cone (apex 0.2 cot 60° below the pad, docs/rocket.md §1).
LandingProblem paper60_case();

/// Throws std::invalid_argument naming the field (and index) and the value.
void validate(const LandingProblem& problem);

enum class Objective {
  MinimumTime,  ///< w_time σ (the published SCpp code)
  MinimumFuel,  ///< −w_fuel m(t_f): maximum final mass (Szmuk & Açıkmeşe 2018)
};

/// How the step of each SOCP is kept where the linearisation holds (docs/scvx.md §3).
enum class TrustRegion {
  /// w_trust Σ_k ‖S⁻¹[Δx_k; Δu_k]‖² + w_trust_sigma (Δσ)² in the cost, every step taken
  /// (SCpp's free-final-time "SC" algorithm; the reference-values.md anchor).
  Penalty,
  /// The same penalty with weights w_trust/r, w_trust_sigma/r and r adapted by the ratio ρ
  /// of actual to predicted decrease of the penalised nonlinear cost; steps with ρ < rho0
  /// are rejected (the SCvx update rule of Mao, Szmuk & Açıkmeşe 2016 and SCpp's
  /// SCvxAlgorithm, applied to the penalty form). The rule starts at the first iterate with
  /// ‖ν‖₁ < nu_tol; every step before it is taken with r = tr_radius0.
  Adaptive,
  /// The same ρ rule on a hard radius: ‖S⁻¹[Δx_k; Δu_k]‖₂ ≤ r per node (SOC) and
  /// |Δσ| ≤ r·t_f,guess, no quadratic penalty (the textbook SCvx subproblem).
  AdaptiveRadius,
  /// SCvx* (Oguri 2023): the hard radius of AdaptiveRadius, the virtual control priced by
  /// an augmented Lagrangian λᵀν + (w/2)‖ν‖² instead of w_virtual‖ν‖₁, the same ρ test on
  /// the merit f + λᵀg + (w/2)‖g‖² of the nonlinear defect g, and λ ← λ + w g, w ← β w
  /// each time the penalised problem is solved to the current accuracy δ (docs/scvx.md §3.2).
  /// Converged = stationary and dynamically feasible (Settings::opt_tol, feas_tol).
  AugmentedLagrangian,
};

/// Plain values; defaults are the SCpp anchor of reference-values.md (K = 50).
struct Settings {
  int K = 50;  ///< nodes
  Objective objective = Objective::MinimumTime;
  double w_time = 1.0;         ///< weight of σ (minimum time)
  double w_fuel = 1.0;         ///< weight of −m_K (minimum fuel)
  double w_virtual = 1e5;      ///< ℓ₁ weight of ν (Szmuk & Açıkmeşe 2018)
  double w_trust = 50.0;       ///< weight of Σ_k η_k, η_k = ‖[Δx_k; Δu_k]‖²
  double w_trust_sigma = 1.0;  ///< weight of (σ − σ̄)²
  /// Weight of Σ_k (τ_roll,k/τ_max)² (τ_max > 0): the time or fuel optimum is indifferent to
  /// how the roll is nulled, and this small effort term makes the roll torque unique (without
  /// it the hard trust region's subproblems lose accuracy on that flat face).
  double w_roll_torque = 1e-3;
  double nu_tol = 1e-5;     ///< converged when ‖ν‖₁ < nu_tol …
  double delta_tol = 1e-3;  ///< … and Σ η < delta_tol (Penalty)
  TrustRegion trust_region = TrustRegion::AugmentedLagrangian;
  // Adaptive trust region (docs/scvx.md §3.1); defaults are SCpp's SCvx.info values.
  double rho0 = 0.0;            ///< ρ < rho0: reject the step, shrink
  double rho1 = 0.25;           ///< rho0 ≤ ρ < rho1: accept, shrink
  double rho2 = 0.9;            ///< rho1 ≤ ρ < rho2: accept, keep; ρ ≥ rho2: accept, grow
  double tr_shrink = 2.0;       ///< r ← r / tr_shrink (SCpp's alpha)
  double tr_grow = 3.2;         ///< r ← r · tr_grow (SCpp's beta)
  double tr_radius0 = 1.0;      ///< initial radius r (scaled units, see scale_trust_region)
  double tr_radius_min = 1e-6;  ///< r is kept in [tr_radius_min, tr_radius_max]
  double tr_radius_max = 10.0;
  /// Converged (Adaptive*) when an accepted step has ‖ν‖₁ < nu_tol and either predicted a
  /// decrease of the penalised cost below cost_tol (SCpp's change_threshold) or Σ η <
  /// delta_tol.
  double cost_tol = 1e-3;
  // SCvx* (AugmentedLagrangian, docs/scvx.md §3.2).
  double al_w0 = 1e3;     ///< initial penalty weight w of the (scaled) defect
  double al_beta = 2.0;   ///< w ← min(al_beta · w, al_w_max) at each multiplier update
  double al_w_max = 1e7;  ///< largest w
  double al_gamma = 0.5;  ///< δ ← al_gamma · δ at each multiplier update
  /// Stationary when an accepted step changes the merit by less than opt_tol relative to
  /// max(1, |f|) …
  double opt_tol = 1e-4;
  /// … and the nonlinear defect ‖S⁻¹g‖₁ of the iterate is below feas_tol.
  double feas_tol = 1e-5;
  int max_iterations = 100;
  // Continuous-time path constraints and final polish (SCvx*, docs/scvx.md §3.3).
  /// After SCvx* has converged: polish the dynamics with the re-integration's integrator and
  /// enforce the path constraints between the nodes (false: nodes only, no polish).
  bool continuous_time = true;
  /// Polished when stationary and the defect ‖S⁻¹g‖₁ against the Dormand–Prince flow is below
  /// polish_feas_tol (divided by 100 each time the re-integration still misses the target).
  double polish_feas_tol = 1e-8;
  /// Accepted largest violation of any path constraint between the nodes (check_path) …
  double path_tol = 1e-7;
  /// … and accepted re-integration miss ‖r − r_f‖, ‖v − v_f‖ at t_f.
  double terminal_tol = 1e-7;
  /// When the check fails, every bound whose margin m between nodes k, k+1 is below
  /// path_margin is tightened at those nodes by path_margin − m.
  double path_margin = 1e-5;
  int max_path_rounds = 10;         ///< tightening / polish rounds before giving up
  int max_polish_iterations = 100;  ///< SCvx* iterations of all rounds together
  int path_check_samples = 16;      ///< sub-grid per interval of the check (then refined)
  double sigma_min = 0.01;          ///< bounds on the final time σ
  double sigma_max = 100.0;
  int rk4_substeps = 6;  ///< RK4 steps per interval (discretisation)
  /// Measure the trust region and ν in scaled units (SCpp's nondimensionalisation: r, v by
  /// L = ‖r(0) − r_f‖, m by m(0), T by m(0)·L); false = raw units.
  bool scale_trust_region = true;
  /// Coordinates of the convexification (discretization.hpp). Inertial needs the final
  /// attitude imposed whenever the final velocity is (v_I,f = C_IB(q_f) v_B,f).
  VelocityFrame velocity_frame = VelocityFrame::Inertial;
  conic::Settings socp = default_socp_settings();

  static conic::Settings default_socp_settings() {
    conic::Settings s;
    s.backend = conic::Backend::Sparse;
    return s;
  }
};

/// Throws std::invalid_argument naming the field and the value.
void validate(const Settings& settings);

enum class Status {
  Unsolved,
  Converged,  ///< Penalty: ‖ν‖₁ < nu_tol and Σ η < delta_tol; Adaptive*: also ΔL < cost_tol;
              ///< AugmentedLagrangian: |ΔJ| < opt_tol·max(1, |f|) and defect < feas_tol
  MaxIterations,         ///< iteration limit reached first (last iterate returned)
  SocpFailed,            ///< an SOCP ended without a solution (see Result::last_socp_status)
  DiscretisationFailed,  ///< non-finite values while integrating the reference
  /// Converged at the nodes, but after max_path_rounds a path constraint is still violated
  /// between them by more than path_tol (Result::path_check says which and by how much).
  PathViolation,
  /// Converged and polished, but the re-integration still misses the target by more than
  /// terminal_tol after max_path_rounds (Result::path_check.terminal).
  TerminalMiss,
};
/// "converged", "max_iterations", "socp_failed", "discretisation_failed", "path_violation",
/// "terminal_miss", "unsolved".
std::string_view to_string(Status status);
/// "penalty", "adaptive", "adaptive_radius", "augmented_lagrangian".
std::string_view to_string(TrustRegion trust_region);

/// One line of the progress table.
struct IterationInfo {
  int iteration = 0;            ///< 1-based
  double cost = 0.0;            ///< the physical objective: t_f (time) or m₀ − m_f (fuel)
  double socp_objective = 0.0;  ///< SOCP objective including penalties (constants dropped)
  double nu_norm1 = 0.0;        ///< ‖ν‖₁ of this iterate
  double trust_sum = 0.0;       ///< Σ_k η_k = Σ_k ‖[x_k − x̄_k; u_k − ū_k]‖²
  double sigma = 0.0;           ///< σ = t_f of this iterate
  double delta_sigma = 0.0;     ///< σ − σ̄
  double defect = 0.0;          ///< max_k ‖F(x_k, u_k, u_{k+1}, σ) − x_{k+1}‖∞ (nonlinear)
  double socp_time_s = 0.0;
  double discretisation_time_s = 0.0;
  int socp_iterations = 0;
  conic::Status socp_status = conic::Status::Unsolved;
  // Adaptive trust region (NaN / true with TrustRegion::Penalty):
  double trust_radius = std::numeric_limits<double>::quiet_NaN();  ///< r of this SOCP
  double rho = std::numeric_limits<double>::quiet_NaN();           ///< actual / predicted decrease
  double predicted_decrease = std::numeric_limits<double>::quiet_NaN();  ///< J(x̄) − L(x)
  double actual_decrease = std::numeric_limits<double>::quiet_NaN();     ///< J(x̄) − J(x)
  /// False: the step was rejected (ρ < rho0); the numbers above describe the candidate and
  /// the reference stays.
  bool accepted = true;
  // AugmentedLagrangian (NaN otherwise):
  double penalty_weight = std::numeric_limits<double>::quiet_NaN();   ///< w of this SOCP
  double multiplier_norm = std::numeric_limits<double>::quiet_NaN();  ///< ‖λ‖∞ of this SOCP
  bool multipliers_updated = false;  ///< λ, w and δ were updated after this iteration
};

/// Boundary errors of a trajectory's last sample against problem.x_final (imposed entries;
/// with final_yaw_free the attitude error is that of q₁, q₂ only).
struct TerminalError {
  double position = 0.0;  ///< ‖r − r_f‖
  double velocity = 0.0;  ///< ‖v − v_f‖
  double attitude = 0.0;  ///< ‖q − q_f‖
  double rate = 0.0;      ///< ‖ω − ω_f‖
};

/// Continuous-time check of the FOH input (check_path): the largest violation of each path
/// constraint anywhere on [0, t_f] of the single-shooting re-integration from x(0) (≥ 0; 0 =
/// holds everywhere), in the units of ConstraintReport, and the miss at t_f.
struct PathCheck {
  double mass = 0.0;         ///< m_dry − m
  double glide_slope = 0.0;  ///< ‖(r − r_f)_xy‖ − tan γ ((r − r_f)_z + d)
  double rate = 0.0;         ///< ‖ω‖ − ω_max
  double thrust_max = 0.0;   ///< ‖T‖ − T_max
  double thrust_min = 0.0;   ///< T_min − ‖T‖
  double gimbal = 0.0;       ///< cos δ ‖T‖ − T_z
  double roll_torque = 0.0;  ///< |τ_roll| − τ_max
  double tilt = 0.0;         ///< cos θ_max − cos θ
  TerminalError terminal;
  bool finite = false;  ///< false: not run, or the re-integration failed
  double worst() const noexcept;
};

struct Result {
  Status status = Status::Unsolved;
  int iterations = 0;
  Eigen::MatrixXd X;   ///< 14×K states at the nodes
  Eigen::MatrixXd U;   ///< 3×K thrust (body frame) at the nodes
  Eigen::MatrixXd nu;  ///< 14×(K−1) virtual control of the last SOCP
  double sigma = 0.0;  ///< final time t_f
  double nu_norm1 = 0.0;
  double trust_sum = 0.0;
  double defect = 0.0;     ///< nonlinear nodal defect of the returned iterate
  int rejected_steps = 0;  ///< SOCPs whose step was rejected (Adaptive)
  conic::Status last_socp_status = conic::Status::Unsolved;
  std::vector<IterationInfo> history;
  /// Continuous-time check of the returned iterate (Settings::continuous_time; finite = false
  /// when it did not run), the tightening rounds it took and the iterations after the first
  /// convergence (polish and rounds; included in iterations).
  PathCheck path_check;
  int path_rounds = 0;
  int polish_iterations = 0;
  double setup_time_s = 0.0;  ///< Solver::setup (pattern, symbolic factorisation)
  double total_time_s = 0.0;  ///< solve(): initial guess + every iteration
  double discretisation_time_s = 0.0;
  double socp_time_s = 0.0;
  double t_f() const noexcept { return sigma; }
  double final_mass() const { return X(0, X.cols() - 1); }
};

class Solver {
 public:
  Solver();
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// Validates problem and settings (std::invalid_argument naming the field), builds the
  /// SOCP pattern once and sets up the conic solver (allocates).
  void setup(const LandingProblem& problem, const Settings& settings = {});

  /// Called after every iteration (progress lines; the callback may allocate).
  void set_progress_callback(std::function<void(const IterationInfo&)> callback);

  /// Runs SCvx from the straight-line initial guess. Never throws; without a callback the
  /// iterations allocate nothing (the history is reserved in setup).
  const Result& solve() noexcept;
  /// Runs SCvx from a given initial guess (X 14×K, U 3×K, sigma).
  const Result& solve(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0, double sigma0) noexcept;

  const Result& result() const noexcept;
  const LandingProblem& problem() const noexcept;
  const Settings& settings() const noexcept;
  /// The straight-line guess of Szmuk & Açıkmeşe: mass, position, velocity interpolated
  /// linearly between the boundary values, attitude and rate those of x(0), hover thrust.
  void initial_guess(Eigen::MatrixXd& X, Eigen::MatrixXd& U, double& sigma) const;
  /// The SOCP as last updated (for dumps and tests).
  const conic::Problem& socp() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A trajectory sampled in physical time: t (N), x (14×N), u (3×N).
struct Trajectory {
  Eigen::VectorXd t;
  Eigen::MatrixXd x;
  Eigen::MatrixXd u;
  Eigen::VectorXi node;  ///< node index at a node sample, −1 between nodes
};

/// The nodes of a result as a trajectory (t_k = σ τ_k).
Trajectory node_trajectory(const Result& result);

/// Single-shooting re-integration of the model from x(0) with the optimised FOH input
/// (adaptive Dormand–Prince, tolerances rtol/atol), sampled `samples_per_interval` times per
/// interval (≥ 1; the nodes are always samples). Allocates.
Trajectory reintegrate(const LandingProblem& problem, const Result& result,
                       int samples_per_interval = 10, double rtol = 1e-10, double atol = 1e-12);

/// Smallest margin of each constraint over a trajectory (≥ 0 means satisfied) and where.
struct ConstraintMargin {
  double value = std::numeric_limits<double>::infinity();
  double time = 0.0;
};
struct ConstraintReport {
  ConstraintMargin mass;  ///< m − m_dry
  ConstraintMargin glide_slope;  ///< tan γ (r_z − r_f,z + d) − ‖(r − r_f)_xy‖ (∞ if γ = 90°)
  ConstraintMargin rate;         ///< ω_max − ‖ω‖
  ConstraintMargin thrust_max;   ///< T_max − ‖T‖
  ConstraintMargin thrust_min;   ///< ‖T‖ − T_min (the non-convex bound, exact)
  ConstraintMargin gimbal;       ///< T_z − cos δ_max ‖T‖
  ConstraintMargin roll_torque;  ///< τ_max − |τ_roll|
  ConstraintMargin tilt;         ///< cos θ − cos θ_max (∞ when inactive)
  double worst() const noexcept;
};
ConstraintReport check_constraints(const LandingProblem& problem, const Trajectory& trajectory);

TerminalError terminal_error(const LandingProblem& problem, const Trajectory& trajectory);
/// The same for one state x (model coordinates).
TerminalError terminal_error(const LandingProblem& problem, const StateVector& x);

/// The continuous-time check of SCvx* (docs/scvx.md §3.3) on the FOH input U (4×K) over
/// [0, σ]: single-shooting Dormand–Prince re-integration from problem.x_initial (as
/// reintegrate, rtol 1e-10), every state constraint evaluated on `samples_per_interval`
/// sub-samples of every interval and its worst sample refined by golden-section search; the
/// input constraints exactly (the FOH segment: ‖T‖ ≥ T_min at its closest point to the origin,
/// the convex bounds at the nodes). Allocates.
PathCheck check_path(const LandingProblem& problem, const Eigen::MatrixXd& U, double sigma,
                     int samples_per_interval = 16);

/// CSV in the closed-loop run layout (docs/scvx.md §Outputs): t, x.<state>, u.<input>, then
/// thrust_norm, gimbal_deg, tilt_deg, glide_margin, node.
std::string trajectory_csv(const Trajectory& trajectory, const LandingProblem& problem);
/// Column names of trajectory_csv, in order.
std::vector<std::string> trajectory_csv_columns();
/// The summary.json document (status, iterations, t_f, fuel, final mass, defect, terminal
/// error of the re-integration, constraint margins, compute-time split, settings).
/// io::write_scvx_outputs (hoclbf/io/scvx_output.hpp) writes these texts to their files.
std::string summary_json(const LandingProblem& problem, const Settings& settings,
                         const Result& result, const Trajectory& dense);

}  // namespace hoclbf::scvx
