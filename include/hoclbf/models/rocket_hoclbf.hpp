// hoclbf::models::RocketController — the HOCLBF (or base CLF-CBF) controller of the 6-DoF
// powered-descent rocket (docs/method.md §8.1–§8.3, choices and tuning: docs/rocket.md).
//
// Built on control::Controller with AUTOMATIC Lie derivatives (no hand derivation):
//   CLFs  position (m=2, group r_I), velocity (m=1, group v_B), attitude (m=2, group q,
//         quaternion), angular rate (m=1, group ω_B) — all relaxed by default;
//   CBFs  dry mass h = m − m_dry (m=1, atom ‖T‖ → SOC), glide slope
//         h = (z + d)² − cot²γ ρ² with the apex d below the pad (m=2, a row switched on once
//         the vehicle is inside the cone), angular rate h = ω_max² − ‖ω‖² (m=1);
//   limits ‖T‖ ≤ T_max (SOC), cos δ_max ‖T‖ ≤ T_z (SOC), T_z ≥ T_min, |τ_roll| ≤ τ_max.
// The input is u = (T_B, τ_roll) (models/rocket6dof.hpp).
// Each step a guidance law (docs/rocket.md §3) turns the position/velocity errors into a
// desired inertial acceleration; from it come the velocity target v_d (rotated into the body
// frame), the attitude target q_d (body z along the desired thrust, current roll kept), the
// rate target ω_d (roll rate 0, nulled by the roll torque) and the thrust reference of the
// tracking term; near the pad a terminal gate holds the descent until the rate and the tilt
// settle, for a bounded time. The PID planner of method.md §5 then forms s_d from these targets.
//
// Usage:
//   hoclbf::models::RocketHoclbfSettings s;              // defaults: docs/rocket.md
//   s.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
//   control::Controller ctrl = hoclbf::models::make_rocket_controller(s, x0);
//   ctrl.reset(x0);                                      // latch from the initial state
//   const auto& r = ctrl.step(t, x);                     // allocation-free, noexcept
//   apply(r.u);                                          // u = (T_B, τ_roll)
#pragma once

#include <Eigen/Core>
#include <memory>
#include <numbers>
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
  bool relaxed = true;      ///< false: hard row, δ ≡ 0 (control::ClfSpec::relaxed)
  double scale = 0.5;       ///< V = scale‖s − s_d‖² (control::ClfSpec::scale)
};

/// Rewards and bounds of one CBF's re-parametrised class-K coefficients p̃ (method.md §3),
/// per coefficient (size = relative degree).
struct RocketCbfTuning {
  std::vector<double> reward{1.0};
  std::vector<double> p_min{0.1};
  std::vector<double> p_max{10.0};
  std::vector<double> p_fixed{1.0};  ///< base CLF-CBF mode
  /// The glide slope only (relative degree 2): braking = ā > 0 gives its HOCBF the braking
  /// first class-K function α₁ = control::braking_class_k(ā, linear_rate) (docs/method.md §3,
  /// docs/rocket.md §1), ψ₁ = ḣ + α₁(h), with ONE coefficient (reward, p_min, p_max, p_fixed of
  /// size 1) and no invariance row. 0: the paper's linear HOCBF with two coefficients.
  double braking = 0.0;
  double linear_rate = 1.5;  ///< α₁'(0) = λ₀ of the braking class-K function
  /// The glide slope only, with braking > 0, HOCLBF mode: ψ_s > 0 gives the row the second
  /// class-K function α₂(ψ₁) = ψ₁ + ψ₁²/ψ_s (ψ₁ ≥ 0; docs/method.md §3.1, docs/rocket.md §1),
  /// ψ̇₁ + p̃α₂(ψ₁) ≥ 0: ψ₁ may decay at the rate p̃(1 + ψ₁/ψ_s), p̃ near the boundary of the
  /// invariant set and faster far from it. 0: the linear second stage ψ̇₁ + p̃ψ₁ ≥ 0.
  double decay_scale = 0.0;
  /// The glide slope only, HOCLBF mode: ā_d ≥ 0, the bound on the inertial acceleration the
  /// controller's model does not have (wind, gusts, thrust and mass errors). The HOCBF row
  /// is tightened by μ(x) = glide_slope_robust_margin(r, …) = 2‖M r̃‖ ā_d, the most such an
  /// acceleration can lower ψ̇₁ (docs/method.md §3.2, docs/rocket.md §1). 0: the nominal row.
  double disturbance_accel = 0.0;
};

/// The glide slope's linear HOCBF: p̃₁ ∈ [3, 6], p̃₂ ∈ [0.01, 2.25] (p̃₁,min² ≥ 4 p̃₂,max, so every
/// pair the program may pick has real negative roots, method.md §3); base p₁ = p₂ = 1.
inline const RocketCbfTuning kGlideSlopeLinearTuning{
    {0.01, 1.0}, {3.0, 0.01}, {6.0, 2.25}, {2.0, 1.0}, 0.0, 1.5, 0.0};
/// The glide slope's braking HOCBF (docs/rocket.md §1): ā, λ₀ and the one coefficient
/// p̃₁ (the rate of ψ̇₁ + p̃₁ψ₁ ≥ 0), the values a file with `braking` starts from.
inline const RocketCbfTuning kGlideSlopeBrakingTuning{{1.0}, {0.01}, {3.0}, {2.0, 1.0},
                                                      20.0,  4.0,    0.0};

/// Which law turns the state into the desired acceleration (docs/rocket.md §3).
enum class RocketGuidanceLaw {
  VelocityField,  ///< §3.1: a saturated velocity field toward the pad, a_cmd = k_v (v_d − v)
  ZemZev,         ///< §3.2: ZEM/ZEV feedback with the shortest thrust-feasible time to go
  /// §3.3: track a trajectory plan (RocketPlanProvider; the scenario files' "scvx_plan" is
  /// the online SCvx planner of scvx/rocket_planner.hpp); the velocity field where no plan
  /// covers the time.
  Planned,
};

/// The guidance law that produces the CLF targets each step (docs/rocket.md §3).
struct RocketGuidance {
  RocketGuidanceLaw law = RocketGuidanceLaw::VelocityField;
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
  /// ZEM/ZEV (§3.2): the plan's thrust acceleration stays within this fraction of T_max/m
  /// (the rest is the CLFs' and the HOCBF's authority to correct and to brake) …
  double zem_thrust_fraction = 0.6;
  double zem_t_go_min = 2.0;    ///< … and its time to go is at least this (gains ∝ 1/t_go²)
  double zem_t_go_max = 100.0;  ///< longest time to go searched
  /// Planned (§3.3): desired velocity v_plan + plan_k_r (r_plan − r); the feedback
  /// acceleration a_fb = k_v (v_d − v), saturated to a_max, tilts the plan's thrust axis
  /// (attitude target) and adds its body-z part to the plan's body thrust (thrust reference);
  /// the rate target is the plan's rate plus k_q times the attitude error.
  double plan_k_r = 1.0;
};

/// A plan's desired state at one time: position, velocity and thrust (inertial), mass,
/// attitude, body rate and the body-frame thrust (with its gimbal).
struct RocketPlanSample {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d thrust_I = Eigen::Vector3d::Zero();
  double m = 1.0;
  Eigen::Vector4d q{1.0, 0.0, 0.0, 0.0};  ///< unit quaternion (scalar first)
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d thrust_B = Eigen::Vector3d::Zero();
};

/// A source of planned desired states for RocketGuidanceLaw::Planned (docs/rocket.md §3.3).
/// reset and prepare run off the control step (they may allocate; they must not throw);
/// sample runs in the step (allocation-free).
class RocketPlanProvider {
 public:
  virtual ~RocketPlanProvider() = default;
  /// Before a run, from its initial state.
  virtual void reset(const Eigen::VectorXd& x0) noexcept = 0;
  /// Before the step at (t, x): e.g. request or activate a re-plan.
  virtual void prepare(double t, const Eigen::VectorXd& x) noexcept = 0;
  /// The plan in force at t; false when none covers t.
  virtual bool sample(double t, RocketPlanSample& out) const noexcept = 0;
};

/// The ZEM/ZEV plan of one step (docs/rocket.md §3.2): the energy-optimal thrust acceleration
/// a(τ) = a_now + (a_end − a_now) τ/t_go from (r, v) to (r_f, v_f) in constant gravity g, for
/// the shortest t_go in [t_go_min, t_go_max] whose a(τ) keeps ‖a‖ ≤ a_limit, a_z ≥ a_z_min
/// and the tilt of a within tilt_max (endpoint checks are exact: each set is convex and a(τ)
/// is a segment). feasible = false: no such t_go; the plan is then the one at t_go_max.
struct ZemZevPlan {
  double t_go = 0.0;
  Eigen::Vector3d a_now = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_end = Eigen::Vector3d::Zero();
  bool feasible = false;
};
struct ZemZevLimits {
  double a_limit = 0.0;
  double a_z_min = 0.0;
  double tilt_max = 0.0;
  double t_go_min = 1.0;
  double t_go_max = 100.0;
};
/// Allocation-free; O(100) evaluations of the closed form.
ZemZevPlan zem_zev_plan(const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& r_f, const Eigen::Vector3d& v_f,
                        const Eigen::Vector3d& g, const ZemZevLimits& limits) noexcept;

/// The terminal gate of the guidance (docs/rocket.md §3, "Terminal gate"): near the pad the
/// descent waits for the attitude and the body rate to settle. With ω_s = rate, θ_s = tilt,
/// z_t = altitude,
///   σ = max(‖ω‖ / ω_s, tilt(q) / θ_s),   s = clamp(σ − 1, 0, 1),
///   w = clamp(2 − (z − z_f) / z_t, 0, 1),
/// the vertical velocity target becomes (1 − s w) v_d,z + s w (−k_z (z − z_f − z_t)):
/// the guidance's own descent while ‖ω‖ ≤ ω_s and tilt ≤ θ_s (s = 0) or above 2 z_t (w = 0),
/// a hold at z_t above the pad once ‖ω‖ ≥ 2ω_s or tilt ≥ 2θ_s (s = 1) below z_t, and a blend
/// in between. The wait is bounded: with τ the time held so far (∫ s w dt, the source's
/// RocketGuidanceSource::terminal_waited) and T_w = wait, β = clamp(τ / T_w − 1, 0, 1),
///   s = (1 − β) clamp(σ / (1 + β) − 1, 0, 1):
/// the gate as above for τ ≤ T_w; over the next T_w its free thresholds grow to 2ω_s, 2θ_s
/// and its hold fades; from τ = 2 T_w it is off. The scenario reader derives the defaults from
/// the landing rule (half its rate and tilt thresholds, twice its arrival radius) and the
/// guidance (wait = 4 ln 2 / k_v).
struct RocketTerminalGate {
  // Defaults: those of the default landing rule (models/rocket_landing.hpp) and guidance.
  double altitude = 0.2;  ///< z_t above the pad [length] (2 × stop_epsilon); 0: gate off
  double rate = 0.05;     ///< ‖ω‖ up to which the descent is free (rate_max / 2) [rad/UT]
  double tilt = 2.5 * std::numbers::pi / 180.0;  ///< tilt up to which it is free (tilt_max / 2)
  /// T_w: full hold up to this much held time, none after twice it [time]; 0: no bound. The
  /// swing envelope of the lateral loop (s² + k_v s + k_v k_xy) decays as e^{−k_v t/2}, so a
  /// free swing shrinks by 4 (the factor 2 the gate waits for, squared) in 4 ln 2 / k_v
  /// (k_v = 0.6 by default); a vehicle still rocking then is driven by what the loop cannot
  /// null (gusts, a rate without torque).
  double wait = 4.0 * std::numbers::ln2 / 0.6;
};

/// The descent gate s·w ∈ [0, 1] of RocketTerminalGate at state x after `waited` = τ of held
/// time (0: the guidance's own descent, 1: hold at the gate's altitude). Allocation-free.
double rocket_terminal_gate(const RocketTerminalGate& gate, const Eigen::Vector3d& r_f,
                            const Eigen::VectorXd& x, double waited = 0.0) noexcept;

/// The fallback chain of a failed step (docs/rocket.md §Fallback): level 1 = the same program
/// with a slack σ ≥ 0 on the glide-slope HOCBF row at cost slack_weight·σ² (only with a glide
/// slope), level 2 = the thrust limits alone (the input closest to the guidance's thrust
/// reference within ‖T‖ ≤ T_max, the gimbal cone and T_z ≥ T_min).
struct RocketFallback {
  bool enabled = true;
  double slack_weight = 1.0;  ///< σ² cost; docs/rocket.md §Fallback gives the reason for 1
};

struct RocketHoclbfSettings {
  Rocket6DoFParameters vehicle;
  control::Mode mode = control::Mode::Hoclbf;
  RocketGuidance guidance;
  RocketTerminalGate terminal;  ///< the descent's terminal gate (docs/rocket.md §3)
  // Defaults = the tuned values of docs/rocket.md §4 (the scenario files repeat them).
  RocketClfTuning position{0.001, 1.0, 0.1, 2.0, 0.1, {}};
  RocketClfTuning velocity{100.0, 1.0, 0.5, 4.0, 0.5, {}};
  RocketClfTuning attitude{1e3, 1.0, 1.0, 10.0, 1.0, {}};
  RocketClfTuning rate{1e4, 1.0, 5.0, 10.0, 5.0, {}};
  RocketCbfTuning dry_mass, rate_limit;
  /// p̃₁ ∈ [3, 6], p̃₂ ∈ [0.01, 2.25]: p̃₁,min² ≥ 4 p̃₂,max, so every pair the program may
  /// pick has real negative roots (method.md §3). Base: p₁ = p₂ = 1 → p̃ = (2, 1).
  RocketCbfTuning glide_slope = kGlideSlopeLinearTuning;
  double thrust_weight = 0.01;  ///< H = diag(thrust_weight·I₃, roll_torque_weight) in uᵀHu
  /// H entry of τ_roll (> 0: the only cost on τ). 1e4 makes the limit torque 2e-3 cost what
  /// the wet hover thrust (2) costs at thrust_weight 0.01: 1e4·(2e-3)² = 0.01·2².
  double roll_torque_weight = 1e4;
  double tracking_weight = 1.0;  ///< W = diag(tracking_weight·I₃, 0) in ‖u − u_ref‖²_W
  conic::Settings solver;
  double theorem1_tolerance = 1e-9;
  RocketFallback fallback;
};

/// Checks every field; throws control::SetupError naming the field (and index) and value.
void validate(const RocketHoclbfSettings& s);

/// Glide-slope function h = (r_z + d)² − cot²γ (r_x² + r_y²) of the cone with its apex at
/// (0, 0, −d) below the pad (docs/rocket.md §1; d = 0: h = rᵀMr, M = diag(−cot²γ, −cot²γ, 1),
/// method.md §8.2).
double glide_slope_h(const Eigen::Vector3d& r, double glide_slope, double apex_depth);
/// The same for the vehicle's γ and d = glide_slope_apex_depth(p).
double glide_slope_h(const Eigen::Vector3d& r, const Rocket6DoFParameters& p);

/// Robust margin of the glide-slope HOCBF row (docs/method.md §3.2): 2‖M r̃‖·ā_d with
/// r̃ = r + d e_z, M = diag(−cot²γ, −cot²γ, 1) — ∂ψ₁/∂ṙ = ∂ḣ/∂ṙ = 2M r̃, so an unmodelled
/// inertial acceleration of norm ≤ ā_d changes ψ̇₁ by at most this much.
double glide_slope_robust_margin(const Eigen::Vector3d& r, double glide_slope, double apex_depth,
                                 double disturbance_accel) noexcept;

/// The guidance quantities of one step (docs/rocket.md §3), all inertial unless noted.
struct RocketGuidanceOutput {
  Eigen::Vector3d v_d;         ///< desired inertial velocity
  Eigen::Vector3d a_cmd;       ///< desired acceleration
  Eigen::Vector3d thrust_I;    ///< desired thrust m (a_cmd − g), tilt and magnitude limited
  Eigen::Vector4d q_d;         ///< attitude target (body z along thrust_I, current roll)
  Eigen::Vector3d omega_d;     ///< body-rate target
  Eigen::Vector3d thrust_B;    ///< thrust reference in the body frame
  double terminal_gate = 0.0;  ///< s·w of RocketTerminalGate applied to v_d,z (0: none)
  double terminal_hold = 0.0;  ///< the same before the wait's decay (its τ grows by it)
  double t_go = 0.0;           ///< ZEM/ZEV: the plan's time to go (0 for the velocity field)
  double zem_weight = 0.0;     ///< ZEM/ZEV: its share of a_cmd and v_d (1 far, 0 after handover)
  bool planned = false;        ///< Planned: a plan gave the targets (false: the field)
};

/// The guidance quantities at state x (docs/rocket.md §3). Allocation-free.
/// zem_weight_max caps the ZEM/ZEV share (the source passes its last share, so the handover
/// to the field is never undone: §3.2); terminal_waited is the terminal gate's held time τ.
/// plan (Planned law only): the plan's desired state at this time; nullptr: the field.
void rocket_guidance(const RocketHoclbfSettings& s, const Eigen::VectorXd& x,
                     RocketGuidanceOutput& out, double zem_weight_max = 1.0,
                     double terminal_waited = 0.0, const RocketPlanSample* plan = nullptr) noexcept;

/// True when r is inside the vehicle's glide-slope cone above the pad's plane (r_z > 0,
/// h(r) ≥ 0).
bool inside_glide_slope(const Eigen::Vector3d& r, const Rocket6DoFParameters& p) noexcept;

/// Whether a start inside the glide-slope cone can be kept there (docs/rocket.md §Viability):
/// the cone lies in the half-space n·(r − a) ≥ 0 behind the wall's tangent plane at the
/// start's azimuth (n the inward wall normal, a = (0, 0, −d) the apex), so the vehicle leaves
/// the cone if it leaves that half-space. Along n it closes at c = −n·v_I and can brake at most at
/// a_n = T_max / m_low + n·g (full thrust along n, attitude freedom ignored; m_low = the mass
/// after burning T_max until the wall is reached, ≥ m_dry): it cannot stop before the wall
/// when c²/(2a_n) > n·(r − a). A warning is therefore certain (no input keeps the vehicle
/// inside); its absence is no guarantee.
struct RocketViability {
  bool checked = false;        ///< false: no glide slope, or the start is outside the cone
  double wall_distance = 0.0;  ///< n·(r − a)
  double closing_speed = 0.0;  ///< c = −n·v_I (≤ 0: moving away from the wall)
  double braking = 0.0;        ///< a_n
  double time_to_wall = 0.0;   ///< d / c (inf when c ≤ 0)
  double time_to_stop = 0.0;   ///< c / a_n (0 when c ≤ 0; inf when a_n ≤ 0)
  double margin = 0.0;         ///< d − c²/(2a_n) (d when c ≤ 0; −inf when a_n ≤ 0)
  bool viable() const noexcept { return !checked || margin >= 0.0; }
};
RocketViability rocket_viability(const Rocket6DoFParameters& vehicle, const Eigen::VectorXd& x0);

/// The rocket's guidance as the controller's per-step reference source (docs/rocket.md §3):
/// before every step it sets the velocity, attitude and rate targets and the thrust
/// reference, and switches the glide-slope HOCBF on once the vehicle is inside the cone (it
/// stays on: the latch of docs/rocket.md §1). reset(x0) decides the latch from x0.
class RocketGuidanceSource final : public control::ReferenceSource {
 public:
  explicit RocketGuidanceSource(const RocketHoclbfSettings& settings);
  /// The Planned law: targets from plan where it covers the time. owner: this source's
  /// reset and prepare drive the plan (the primary controller's source); the fallbacks'
  /// sources share the plan and only read it.
  RocketGuidanceSource(const RocketHoclbfSettings& settings,
                       std::shared_ptr<RocketPlanProvider> plan, bool owner);
  void update(double t, const Eigen::VectorXd& x, control::Controller& c) noexcept override;
  void reset(const Eigen::VectorXd& x0, control::Controller& c) noexcept override;
  void prepare(double t, const Eigen::VectorXd& x) noexcept override;
  const RocketGuidanceOutput& last() const noexcept { return g_; }
  /// The terminal gate's held time τ = ∫ s w dt since reset (RocketTerminalGate::wait).
  double terminal_waited() const noexcept { return terminal_waited_; }
  const RocketPlanProvider* plan() const noexcept { return plan_.get(); }

 private:
  RocketHoclbfSettings settings_;
  std::shared_ptr<RocketPlanProvider> plan_;
  bool plan_owner_ = false;
  RocketPlanSample sample_;
  RocketGuidanceOutput g_;
  double zem_weight_max_ = 1.0;
  double terminal_waited_ = 0.0;
  double last_t_ = 0.0;
  bool has_last_t_ = false;
  Eigen::VectorXd target3_, target4_, u_ref_;
};

// Fixed order of the rocket controller's CLFs and CBFs (log columns).
inline constexpr int kRocketClfPosition = 0, kRocketClfVelocity = 1, kRocketClfAttitude = 2,
                     kRocketClfRate = 3;
inline constexpr int kRocketCbfDryMass = 0, kRocketCbfRate = 1, kRocketCbfGlideSlope = 2;

/// The rocket's HOCLBF (or base CLF-CBF) controller: one control::Controller with the
/// glide-slope HOCBF row (γ < 90°; off until the vehicle is inside the cone) and a
/// RocketGuidanceSource as its reference source. x_nominal seeds the relative-degree check
/// and the fallback (hover) thrust. Throws control::SetupError naming the field.
/// plan: the Planned law's plan (required for it, ignored by the other laws).
control::Controller make_rocket_controller(const RocketHoclbfSettings& settings,
                                           const Eigen::VectorXd& x_nominal,
                                           std::shared_ptr<RocketPlanProvider> plan = nullptr);
/// The fallback levels of docs/rocket.md §Fallback, in order (empty when
/// settings.fallback.enabled is false): the glide-slope-relaxed program (γ < 90° only), then
/// the thrust limits alone. Each has its own RocketGuidanceSource. For
/// sim::ControllerLaw(primary, fallbacks). Throws control::SetupError naming the field.
std::vector<control::Controller> make_rocket_fallbacks(
    const RocketHoclbfSettings& settings, const Eigen::VectorXd& x_nominal,
    std::shared_ptr<RocketPlanProvider> plan = nullptr);
inline constexpr int kRocketFallbackRelaxed = 1, kRocketFallbackThrustLimits = 2;

/// The guidance source of a controller made by make_rocket_controller (nullptr otherwise).
const RocketGuidanceSource* rocket_guidance_source(const control::Controller& c) noexcept;

/// The control::System of the rocket (u = (T_B, τ_roll), w = (u, ‖T_B‖), atom "thrust_norm").
control::System rocket_system(const Rocket6DoF& model);
/// CLF/CBF specs and input limits, as the controller builds them (for tests and dumps).
std::vector<control::ClfSpec> rocket_clfs(const RocketHoclbfSettings& s);
/// dry_mass, rate_limit and (γ < 90°) glide_slope, the last with active = false.
std::vector<control::CbfSpec> rocket_cbfs(const RocketHoclbfSettings& s);
control::InputLimits rocket_input_limits(const Rocket6DoFParameters& p);

}  // namespace hoclbf::models
