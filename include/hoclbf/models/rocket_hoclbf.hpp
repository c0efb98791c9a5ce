// hoclbf::models::RocketController — the HOCLBF (or base CLF-CBF) controller of the 6-DoF
// powered-descent rocket (docs/method.md §8.1–§8.3, choices and tuning: docs/rocket.md).
//
// Built on control::Controller with AUTOMATIC Lie derivatives (no hand derivation):
//   CLFs  position (m=2, group r_I), velocity (m=1, group v_B), attitude (m=2, group q,
//         quaternion), angular rate (m=1, group ω_B) — all relaxed;
//   CBFs  dry mass h = m − m_dry (m=1, atom ‖T‖ → SOC), glide slope h = rᵀMr (m=2, only once
//         the vehicle is inside the cone), angular rate h = ω_max² − ‖ω‖² (m=1);
//   limits ‖T‖ ≤ T_max (SOC), cos δ_max ‖T‖ ≤ T_z (SOC), T_z ≥ T_min.
// Each step a guidance law (docs/rocket.md §3) turns the position/velocity errors into a
// desired inertial acceleration; from it come the velocity target v_d (rotated into the body
// frame), the attitude target q_d (body z along the desired thrust, current roll kept: roll is
// uncontrollable), the rate target ω_d and the thrust reference of the tracking term. The PID
// planner of method.md §5 then forms s_d from these targets.
//
// Usage:
//   hoclbf::models::RocketHoclbfSettings s;              // defaults: docs/rocket.md
//   s.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
//   hoclbf::models::RocketController ctrl(s, x0);        // builds (and validates) everything
//   const auto& r = ctrl.step(t, x);                     // allocation-free, noexcept
//   apply(r.u);                                          // body-frame thrust T_B
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::models {

/// Weights and bounds of one relaxed CLF (method.md §2, §4). Defaults: docs/rocket.md.
struct RocketClfTuning {
  double delta_weight = 1.0;  ///< Q_i of δ_i²
  double rate_reward = 1.0;   ///< R_i of −R_i c_i (HOCLBF)
  double rate_min = 0.1;      ///< c bounds (HOCLBF)
  double rate_max = 2.0;
  double rate_fixed = 1.0;  ///< c in base CLF-CBF mode
  control::PidGains gains;  ///< PID planner of method.md §5 (default s_d = target)
};

/// Rewards and bounds of one CBF's re-parametrised class-K coefficients p̃ (method.md §3),
/// per coefficient (size = relative degree).
struct RocketCbfTuning {
  std::vector<double> reward{1.0};
  std::vector<double> p_min{0.1};
  std::vector<double> p_max{10.0};
  std::vector<double> p_fixed{1.0};  ///< base CLF-CBF mode
};

/// The guidance law that produces the CLF targets each step (docs/rocket.md §3).
struct RocketGuidance {
  Eigen::Vector3d r_f{0.0, 0.0, 0.0};   ///< landing site (position CLF target), inertial
  Eigen::Vector3d v_f{0.0, 0.0, -0.1};  ///< touchdown velocity, inertial
  double k_xy = 0.7;                    ///< desired horizontal velocity −k_xy (r − r_f)_xy …
  double v_xy_max = 0.7;                ///< … saturated to this norm
  double k_z = 0.3;      ///< desired vertical velocity v_f,z − k_z (z − z_f − κρ) …
  double v_z_max = 1.0;  ///< … saturated to this descent speed (plus |v_f,z|)
  /// κ: descend only while above the guidance cone z − z_f ≥ κ ρ, ρ = ‖(r − r_f)_xy‖, so the
  /// vehicle closes the lateral error before it comes down (and climbs back if below).
  double descent_cone = 1.0;
  double k_v = 0.6;             ///< desired acceleration k_v (v_d − v_I)
  double a_max = 1.0;           ///< … saturated to this norm
  double tilt_max = 0.5;        ///< largest tilt of the desired thrust direction [rad]
  double k_q = 1.0;             ///< rate target ω_d = k_q · 2 vec(q* ⊗ q_d) …
  double omega_fraction = 0.8;  ///< … saturated to this fraction of ω_max
};

struct RocketHoclbfSettings {
  Rocket6DoFParameters vehicle;
  control::Mode mode = control::Mode::Hoclbf;
  RocketGuidance guidance;
  // Defaults = the tuned values of docs/rocket.md §4 (the scenario files repeat them).
  RocketClfTuning position{0.001, 1.0, 0.1, 2.0, 0.1, {}};
  RocketClfTuning velocity{100.0, 1.0, 0.5, 4.0, 0.5, {}};
  RocketClfTuning attitude{1e3, 1.0, 1.0, 10.0, 1.0, {}};
  RocketClfTuning rate{1e4, 1.0, 5.0, 10.0, 5.0, {}};
  RocketCbfTuning dry_mass, rate_limit;
  /// p̃₁ ∈ [3, 6], p̃₂ ∈ [0.01, 2.25]: p̃₁,min² ≥ 4 p̃₂,max, so every pair the program may
  /// pick has real negative roots (method.md §3). Base: p₁ = p₂ = 1 → p̃ = (2, 1).
  RocketCbfTuning glide_slope{{0.01, 1.0}, {3.0, 0.01}, {6.0, 2.25}, {2.0, 1.0}};
  double thrust_weight = 0.01;   ///< H = thrust_weight·I in uᵀHu
  double tracking_weight = 1.0;  ///< W = tracking_weight·I in ‖T − T_ref‖²_W
  conic::Settings solver;
  double theorem1_tolerance = 1e-9;
};

/// Checks every field; throws control::SetupError naming the field (and index) and value.
void validate(const RocketHoclbfSettings& s);

/// Glide-slope function h = rᵀMr, M = diag(−cot²γ, −cot²γ, 1) (method.md §8.2).
double glide_slope_h(const Eigen::Vector3d& r, double glide_slope);

/// The guidance quantities of one step (docs/rocket.md §3), all inertial unless noted.
struct RocketGuidanceOutput {
  Eigen::Vector3d v_d;       ///< desired inertial velocity
  Eigen::Vector3d a_cmd;     ///< desired acceleration
  Eigen::Vector3d thrust_I;  ///< desired thrust m (a_cmd − g), tilt and magnitude limited
  Eigen::Vector4d q_d;       ///< attitude target (body z along thrust_I, current roll)
  Eigen::Vector3d omega_d;   ///< body-rate target
  Eigen::Vector3d thrust_B;  ///< thrust reference in the body frame
};

class RocketController {
 public:
  /// Builds the controller(s); x_nominal seeds the relative-degree check. Throws
  /// control::SetupError (validate()) or std::invalid_argument (vehicle parameters).
  RocketController(const RocketHoclbfSettings& settings, const Eigen::VectorXd& x_nominal);
  ~RocketController();
  RocketController(RocketController&&) noexcept;
  RocketController& operator=(RocketController&&) noexcept;

  /// One control step: guidance, targets, then the per-step program. Allocation-free,
  /// never throws. Latches the glide-slope CBF on once h(r) ≥ 0 with r_z > 0.
  const control::StepResult& step(double t, const Eigen::VectorXd& x) noexcept;
  /// Guidance at (t, x) without stepping (allocation-free).
  void guidance(const Eigen::VectorXd& x, RocketGuidanceOutput& out) const noexcept;

  /// Planner reset and glide-slope latch back to the initial (outside/inside) decision.
  void reset(const Eigen::VectorXd& x0) noexcept;

  /// True once the glide-slope CBF is in the program (always false for γ = 90°).
  bool glide_slope_active() const noexcept { return glide_active_; }
  /// True if the scenario has a glide-slope constraint at all (γ < 90°).
  bool has_glide_slope() const noexcept { return static_cast<bool>(with_glide_); }

  const RocketHoclbfSettings& settings() const noexcept { return settings_; }
  const Rocket6DoF& model() const noexcept { return model_; }
  /// The controller in use now (with the glide-slope CBF once it is active).
  const control::Controller& active() const noexcept;
  const control::Controller& without_glide_slope() const noexcept { return *without_glide_; }
  /// Null when γ = 90°.
  const control::Controller* with_glide_slope() const noexcept { return with_glide_.get(); }
  const RocketGuidanceOutput& last_guidance() const noexcept { return g_; }

  // Fixed order of the CLFs and CBFs in both controllers (log columns).
  static constexpr int kClfPosition = 0, kClfVelocity = 1, kClfAttitude = 2, kClfRate = 3;
  static constexpr int kCbfDryMass = 0, kCbfRate = 1, kCbfGlideSlope = 2;

 private:
  RocketHoclbfSettings settings_;
  Rocket6DoF model_;
  std::unique_ptr<control::Controller> without_glide_, with_glide_;
  bool glide_active_ = false;
  RocketGuidanceOutput g_;
  Eigen::VectorXd target3_, target4_;
};

/// The control::System of the rocket (w = (T_B, ‖T_B‖), atom "thrust_norm").
control::System rocket_system(const Rocket6DoF& model);
/// CLF/CBF specs and input limits, as the controller builds them (for tests and dumps).
std::vector<control::ClfSpec> rocket_clfs(const RocketHoclbfSettings& s);
std::vector<control::CbfSpec> rocket_cbfs(const RocketHoclbfSettings& s, bool glide_slope);
control::InputLimits rocket_input_limits(const Rocket6DoFParameters& p);

}  // namespace hoclbf::models
