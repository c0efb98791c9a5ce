// Private to the SCvx layer: the solver's state (Solver::Impl) shared by the files that
// build the SOCP (subproblem.cpp), iterate (iteration.cpp) and own the public Solver
// (solver.cpp), and the small helpers they share.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hoclbf/math/integrators.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::scvx::detail {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Throws std::invalid_argument "field = value: why" (the validation messages).
[[noreturn]] inline void fail(const std::string& field, const std::string& value,
                              const std::string& why) {
  throw std::invalid_argument(field + " = " + value + ": " + why);
}

/// Dormand–Prince settings of reintegrate() for K nodes (rtol 1e-10, atol 1e-12, at least two
/// steps per interval).
math::Dopri5Settings reintegration_settings(int K);

/// The continuous-time check of check_path() with its buffers allocated once (path_check.cpp).
class PathChecker {
 public:
  /// Rows of interval_violation(): the constraints the solver tightens, and the mass.
  enum Row { kRate, kGlide, kTilt, kThrustMin, kMass, kRows };
  PathChecker(const LandingProblem& problem, int K, int samples);
  /// Fills out; false when the re-integration fails (out.finite = false). Allocation-free.
  bool run(const Eigen::MatrixXd& U, double sigma, PathCheck& out) noexcept;
  /// Largest violation per row and interval (kRows × (K − 1); −∞ when inactive) of the last
  /// run().
  const Eigen::MatrixXd& interval_violation() const noexcept { return violation_; }

 private:
  double margin(int row, const StateVector& x, bool at_end) const noexcept;
  LandingProblem problem_;
  models::Rocket6DoF model_;
  int K_, M_;
  math::Dopri5<StateVector> ode_, ode_refine_;
  Eigen::MatrixXd xs_, violation_;
  bool glide_ = false, tilt_ = false, r_final_fixed_ = true;
  double tan_glide_ = 0.0, apex_depth_ = 0.0, cos_tilt_max_ = 1.0;
};

}  // namespace hoclbf::scvx::detail

namespace hoclbf::scvx {

struct Solver::Impl {
  LandingProblem problem;
  Settings settings;
  models::Rocket6DoF model;
  std::unique_ptr<Discretization> disc;
  conic::Solver socp_solver;
  conic::Problem socp;  // pattern + the values of the last update (for dumps)
  std::function<void(const IterationInfo&)> callback;
  Result result;

  int K = 0, n = 0, m = 0;
  // Variable offsets.
  static constexpr int kNode = kNx + kNu;  // (x_k, u_k) per node: 18
  int ix(int k) const { return kNode * k; }
  int iu(int k) const { return kNode * k + kNx; }
  int isigma() const { return kNode * K; }
  int inup(int k) const { return kNode * K + 1 + kNx * k; }
  int inum(int k) const { return kNode * K + 1 + kNx * (K - 1) + kNx * k; }

  // Positions in A's valuePtr of the entries rewritten every iteration.
  std::vector<int> pos_A, pos_Bm, pos_Bp, pos_S;  // per interval, column-major blocks
  std::vector<int> pos_tmin;                      // per node, 3 entries
  int row_dyn = 0;                                // first dynamics row (b = z_k)
  // Adaptive trust region: the two σ rows and the first row of the per-node SOC(19)s; the
  // radius enters b only, so the pattern never changes.
  bool adaptive = false;  // ρ test on (Adaptive, AdaptiveRadius)
  bool hard = false;      // radius as cones (AdaptiveRadius, AugmentedLagrangian), else as the
                          // penalty weight
  bool al = false;        // SCvx*: ν priced by λᵀν + (w/2)‖ν‖² (AugmentedLagrangian)
  // SCvx*: multipliers λ (14×(K−1), scaled units), weight w, inner accuracy δ; scaled
  // nonlinear defects g of the reference and of the candidate; P positions of ν±.
  Eigen::MatrixXd lambda, g_ref, g_new;
  double al_w = 0.0;
  std::vector<int> pos_P_nu;
  std::vector<double> P_values;
  int row_tr_sigma = -1, row_tr = -1;
  double radius = 0.0, sigma_scale = 1.0;
  double roll_weight = 0.0;  // w_roll_torque/τ_max² (0 without roll control)
  std::vector<double> A_values, b_values, q_values;
  Eigen::VectorXd q_base;  // the constant part of q
  StateVector x0_f, xf_f;  // boundary values in the convexification coordinates
  // 1/s and 1/s² of the (x, u) entries: trust region and ν are measured in scaled units.
  Eigen::Matrix<double, kNx + kNu, 1> inv_scale, inv_scale2;

  // Reference (previous iterate) and the current iterate.
  Eigen::MatrixXd X_ref, U_ref, X_new, U_new;
  double sigma_ref = 0.0;
  double z_sigma = 0.0;  // σ of the last SOCP solution (SCvx*)

  // Continuous time (docs/scvx.md §3.3). accurate: the defects are measured against the
  // Dormand–Prince flow of reintegrate(), flow_corr = that flow − the RK4 flow of the
  // reference, added to z_k. tighten (rows of PathChecker::Row but the mass, × K) lowers the
  // node bounds; row_path the first row of each bound (−1: none), b_base the untightened b.
  std::unique_ptr<detail::PathChecker> checker;
  math::Dopri5<StateVector> flow_ode{kNx};
  bool accurate = false;
  Eigen::MatrixXd flow_corr, tighten;
  std::vector<int> row_path[detail::PathChecker::kMass];
  std::vector<double> b_base;
  double tilt_unit = 1.0;  // d‖(q₁, q₂)‖ per unit of cos θ at the tilt bound

  Impl() : model() {}

  // subproblem.cpp: the SOCP pattern (setup) and the values of each iteration.
  void build();
  void write_iteration_data();
  void write_trust_region();
  void write_augmented_lagrangian();
  // iteration.cpp: the SCvx loop and what it measures.
  double objective(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, double sigma) const;
  double nonlinear_penalty(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, double sigma,
                           double& defect_inf) noexcept;
  void extract(const Eigen::VectorXd& z, double& nu1, double& trust, double& sigma_new);
  const Result& run(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0, double sigma0) noexcept;
  // SCvx* (docs/scvx.md §3.2): the merit f + λᵀg + (w/2)‖g‖² of scaled defects g.
  double al_merit(double f, const Eigen::MatrixXd& g) const noexcept;
  double candidate_defects(double& defect_inf) noexcept;  // g_new of (X_new, U_new, σ_new)
  void run_augmented_lagrangian(Result& r, double nan) noexcept;
  // SCvx* iterations until converged (stationary, defect ≤ feas_tol; returns true) or
  // max_it SOCPs or a failure (r.status set). restore: the first solved step is taken
  // whatever its ratio (the node bounds have just been tightened, so the reference is
  // outside the convex constraints and the ratio test has no descent to measure).
  // stalled: ended by a rejected polish step that predicted only round-off (returns false).
  bool al_loop(Result& r, double nan, int max_it, double feas_tol, bool restore,
               bool& stalled) noexcept;
  StateVector accurate_flow(int k, const StateVector& x, const InputVector& u0,
                            const InputVector& u1, double sigma) noexcept;
  void write_path_bounds();
  // Tightens the node bounds where the last check found a violation; false when nothing
  // could be tightened.
  bool tighten_from_check() noexcept;
  // Linearises about (X_ref, U_ref, σ_ref) and loads the SOCP's A; returns the reference's
  // defect, or a non-finite value (status DiscretisationFailed, the time since t0 booked)
  // when the reference does not integrate.
  double discretise_reference(IterationInfo& info, Result& r,
                              detail::Clock::time_point t0) noexcept;
};

}  // namespace hoclbf::scvx
