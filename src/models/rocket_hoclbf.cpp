// The rocket's CLFs, CBFs, input limits and guidance (docs/method.md §8.1–§8.3; the choices
// and their reasons: docs/rocket.md).
#include "hoclbf/models/rocket_hoclbf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string_view>

#include "hoclbf/math/format.hpp"
#include "hoclbf/math/quaternion.hpp"

namespace hoclbf::models {

namespace {

using control::SetupError;

std::string num(double v) {
  return math::format_number(v);
}

void check_finite(double v, const std::string& field) {
  if (!std::isfinite(v))
    throw SetupError("rocket settings: " + field + " = " + num(v) + " must be finite");
}
void check_positive(double v, const std::string& field) {
  if (!(std::isfinite(v) && v > 0.0))
    throw SetupError("rocket settings: " + field + " = " + num(v) + " must be > 0");
}
void check_nonnegative(double v, const std::string& field) {
  if (!(std::isfinite(v) && v >= 0.0))
    throw SetupError("rocket settings: " + field + " = " + num(v) + " must be >= 0");
}

void check_clf(const RocketClfTuning& c, const std::string& name) {
  check_nonnegative(c.delta_weight, name + ".delta_weight");
  check_finite(c.rate_reward, name + ".rate_reward");
  check_positive(c.rate_min, name + ".rate_min");
  check_positive(c.rate_max, name + ".rate_max");
  if (c.rate_min > c.rate_max)
    throw SetupError("rocket settings: " + name + ".rate_min = " + num(c.rate_min) +
                     " > rate_max = " + num(c.rate_max));
  check_positive(c.rate_fixed, name + ".rate_fixed");
  check_positive(c.scale, name + ".scale");
  check_finite(c.gains.kp, name + ".kp");
  check_finite(c.gains.ki, name + ".ki");
  check_finite(c.gains.kd, name + ".kd");
}

void check_cbf(const RocketCbfTuning& c, const std::string& name, std::size_t m) {
  check_nonnegative(c.braking, name + ".braking");
  check_nonnegative(c.disturbance_accel, name + ".disturbance_accel");
  if (c.disturbance_accel > 0.0 && m != 2)
    throw SetupError("rocket settings: " + name + ".disturbance_accel = " +
                     num(c.disturbance_accel) + " applies to the glide slope only");
  check_positive(c.linear_rate, name + ".linear_rate");
  check_nonnegative(c.decay_scale, name + ".decay_scale");
  if (c.decay_scale > 0.0 && !(c.braking > 0.0))
    throw SetupError("rocket settings: " + name + ".decay_scale = " + num(c.decay_scale) +
                     " needs braking > 0");
  if (c.braking > 0.0 && m != 2)
    throw SetupError("rocket settings: " + name + ".braking = " + num(c.braking) +
                     " needs a CBF of relative degree 2");
  // The HOCLBF program has one coefficient with the braking class-K function; the base
  // mode's fixed p̃ keep the relative degree (the paper's linear HOCBF).
  const std::size_t m_base = m;
  auto vec = [&](const std::vector<double>& v, const char* field, bool positive) {
    const std::size_t m = std::string_view(field) == "p_fixed" || !(c.braking > 0.0) ? m_base : 1;
    if (v.size() != m)
      throw SetupError(
          "rocket settings: " + name + "." + field + " has " + std::to_string(v.size()) +
          " entries, expected " + std::to_string(m) +
          (m < m_base ? " (one coefficient with braking > 0)" : " (the relative degree)"));
    for (std::size_t j = 0; j < m; ++j) {
      const std::string f = name + "." + field + "[" + std::to_string(j) + "]";
      if (positive)
        check_positive(v[j], f);
      else
        check_finite(v[j], f);
    }
  };
  vec(c.reward, "reward", false);
  vec(c.p_min, "p_min", true);
  vec(c.p_max, "p_max", true);
  vec(c.p_fixed, "p_fixed", true);
  for (std::size_t j = 0; j < c.p_min.size(); ++j)
    if (c.p_min[j] > c.p_max[j])
      throw SetupError("rocket settings: " + name + ".p_min[" + std::to_string(j) +
                       "] = " + num(c.p_min[j]) + " > p_max = " + num(c.p_max[j]));
}

double cot_squared(double glide_slope) {
  const double t = std::tan(glide_slope);
  return 1.0 / (t * t);
}

// Saturates v to norm ≤ limit in place.
template <class V>
void saturate(V& v, double limit) {
  const double n = v.norm();
  if (n > limit && n > 0.0) v *= limit / n;
}

// The desired thrust T (inertial) with its tilt and magnitude limited to what the vehicle can
// do, and the attitude target along it: q_d = swing(e_z → T/‖T‖) ⊗ twist(q), body z along the
// thrust, the current roll about body z kept, so the attitude CLF asks nothing of roll (the
// heading does not matter to an axisymmetric vehicle or to the landing rule, and holding one
// would spend reaction-control torque; roll is damped by the rate CLF, ω_d,z = 0). Both laws
// of rocket_guidance (docs/rocket.md §3.1, §3.3) use it. Returns ω_d's attitude part
// 2 k_q vec(q* ⊗ q_d) (small-angle: ω ≈ 2 vec(q* ⊗ q_d) per unit time).
Eigen::Vector3d limit_thrust_and_target_attitude(Eigen::Vector3d T, const Eigen::Vector4d& q,
                                                 const RocketGuidance& G,
                                                 const Rocket6DoFParameters& P,
                                                 RocketGuidanceOutput& out) noexcept {
  T(2) = std::max(T(2), P.T_min);
  Eigen::Vector2d T_xy = T.head<2>();
  saturate(T_xy, std::tan(G.tilt_max) * T(2));
  T.head<2>() = T_xy;
  saturate(T, P.T_max);
  out.thrust_I = T;
  const Eigen::Vector3d b = T.normalized();
  Eigen::Vector4d swing(1.0 + b(2), -b(1), b(0), 0.0);
  swing.normalize();
  Eigen::Vector4d twist(q(0), 0.0, 0.0, q(3));
  const double tn = twist.norm();
  twist = tn > 1e-9 ? Eigen::Vector4d(twist / tn) : Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);
  out.q_d = math::product(swing, twist);
  if (out.q_d.dot(q) < 0.0) out.q_d = -out.q_d;
  const Eigen::Vector4d q_err = math::product(math::conjugate(q), out.q_d);
  return 2.0 * G.k_q * q_err.tail<3>();
}

// The controller settings every level of the rocket controller shares (docs/rocket.md §4).
control::ControllerSettings rocket_controller_settings(const RocketHoclbfSettings& settings,
                                                       const Rocket6DoF& model,
                                                       const Eigen::VectorXd& x_nominal) {
  control::ControllerSettings cs;
  cs.mode = settings.mode;
  // u = (T, τ_roll): H = diag(thrust_weight I₃, roll_torque_weight); the thrust tracking term
  // leaves τ out (its reference, 0, is what the effort term already pulls it to).
  constexpr int kT = Rocket6DoF::kRollTorque;
  cs.H = Eigen::MatrixXd::Zero(Rocket6DoF::kInputDim, Rocket6DoF::kInputDim);
  cs.H.topLeftCorner<3, 3>().diagonal().setConstant(settings.thrust_weight);
  cs.H(kT, kT) = settings.roll_torque_weight;
  if (settings.tracking_weight > 0.0) {
    cs.W = Eigen::MatrixXd::Zero(Rocket6DoF::kInputDim, Rocket6DoF::kInputDim);
    cs.W.topLeftCorner<3, 3>().diagonal().setConstant(settings.tracking_weight);
  }
  // Before the first solved step (a failed first step), hold the hover thrust at x_nominal
  // and no roll torque.
  cs.fallback_input = model.hover_input(x_nominal);
  cs.u_ref = cs.fallback_input;
  cs.solver = settings.solver;
  cs.theorem1_tolerance = settings.theorem1_tolerance;
  return cs;
}

}  // namespace

void validate(const RocketHoclbfSettings& s) {
  try {
    validate(s.vehicle);
  } catch (const std::invalid_argument& e) {
    throw SetupError(std::string("rocket settings: ") + e.what());
  }
  const RocketGuidance& g = s.guidance;
  for (int i = 0; i < 3; ++i) {
    check_finite(g.r_f(i), "guidance.r_f[" + std::to_string(i) + "]");
    check_finite(g.v_f(i), "guidance.v_f[" + std::to_string(i) + "]");
  }
  check_nonnegative(g.k_xy, "guidance.k_xy");
  check_positive(g.v_xy_max, "guidance.v_xy_max");
  check_nonnegative(g.k_z, "guidance.k_z");
  check_positive(g.v_z_max, "guidance.v_z_max");
  check_nonnegative(g.descent_cone, "guidance.descent_cone");
  check_positive(g.k_v, "guidance.k_v");
  check_positive(g.a_max, "guidance.a_max");
  if (!(g.tilt_max > 0.0 && g.tilt_max < std::numbers::pi / 2.0))
    throw SetupError("rocket settings: guidance.tilt_max = " + num(g.tilt_max) +
                     " must lie in (0, pi/2) rad");
  check_nonnegative(g.k_q, "guidance.k_q");
  if (!(g.omega_fraction > 0.0 && g.omega_fraction <= 1.0))
    throw SetupError("rocket settings: guidance.omega_fraction = " + num(g.omega_fraction) +
                     " must lie in (0, 1]");
  if (!(g.zem_thrust_fraction > 0.0 && g.zem_thrust_fraction <= 1.0))
    throw SetupError("rocket settings: guidance.thrust_fraction = " + num(g.zem_thrust_fraction) +
                     " must lie in (0, 1]");
  check_positive(g.zem_t_go_min, "guidance.t_go_min");
  if (!(g.zem_t_go_max > g.zem_t_go_min) || !std::isfinite(g.zem_t_go_max))
    throw SetupError("rocket settings: guidance.t_go_max = " + num(g.zem_t_go_max) +
                     " must be finite and > t_go_min = " + num(g.zem_t_go_min));
  check_nonnegative(g.plan_k_r, "guidance.plan_k_r");
  check_nonnegative(s.terminal.altitude, "terminal.altitude");
  check_positive(s.terminal.rate, "terminal.rate");
  check_nonnegative(s.terminal.wait, "terminal.wait");
  if (!(s.terminal.tilt > 0.0 && s.terminal.tilt < std::numbers::pi / 2.0))
    throw SetupError("rocket settings: terminal.tilt = " + num(s.terminal.tilt) +
                     " must lie in (0, pi/2) rad");
  check_clf(s.position, "position");
  check_clf(s.velocity, "velocity");
  check_clf(s.attitude, "attitude");
  check_clf(s.rate, "rate");
  check_cbf(s.dry_mass, "dry_mass", 1);
  check_cbf(s.rate_limit, "rate_limit", 1);
  check_cbf(s.glide_slope, "glide_slope", 2);
  check_nonnegative(s.thrust_weight, "thrust_weight");
  check_positive(s.roll_torque_weight, "roll_torque_weight");
  check_nonnegative(s.tracking_weight, "tracking_weight");
  if (!(s.thrust_weight + s.tracking_weight > 0.0))
    throw SetupError("rocket settings: thrust_weight + tracking_weight must be > 0");
  check_nonnegative(s.theorem1_tolerance, "theorem1_tolerance");
  check_positive(s.fallback.slack_weight, "fallback.slack_weight");
}

double glide_slope_h(const Eigen::Vector3d& r, double glide_slope, double apex_depth) {
  const double z = r(2) + apex_depth;
  return z * z - cot_squared(glide_slope) * (r(0) * r(0) + r(1) * r(1));
}

double glide_slope_h(const Eigen::Vector3d& r, const Rocket6DoFParameters& p) {
  return glide_slope_h(r, p.glide_slope, glide_slope_apex_depth(p));
}

double glide_slope_robust_margin(const Eigen::Vector3d& r, double glide_slope, double apex_depth,
                                 double disturbance_accel) noexcept {
  const double k = cot_squared(glide_slope);
  const double z = r(2) + apex_depth;
  // ‖M r̃‖ with M = diag(−k, −k, 1).
  return 2.0 * disturbance_accel * std::sqrt(z * z + k * k * (r(0) * r(0) + r(1) * r(1)));
}

control::System rocket_system(const Rocket6DoF& model) {
  return control::System::from_model(Rocket6DoF::kStateDim, Rocket6DoF::kInputDim,
                                     {control::Atom::norm("thrust_norm", {0, 1, 2})}, model);
}

std::vector<control::ClfSpec> rocket_clfs(const RocketHoclbfSettings& s) {
  auto spec = [](std::string name, int m, int dim, control::VectorField group,
                 Eigen::VectorXd target, const RocketClfTuning& t, bool quaternion) {
    control::ClfSpec c;
    c.name = std::move(name);
    c.relative_degree = m;
    c.group_dim = dim;
    c.group = std::move(group);
    c.target = std::move(target);
    c.quaternion = quaternion;
    c.gains = t.gains;
    c.relaxed = t.relaxed;
    c.scale = t.scale;
    c.delta_weight = t.delta_weight;
    c.hoclbf.rate_reward = t.rate_reward;
    c.hoclbf.rate_min = t.rate_min;
    c.hoclbf.rate_max = t.rate_max;
    c.base.rate_fixed = t.rate_fixed;
    return c;
  };
  using R = Rocket6DoF;
  // Groups of method.md §8.1. The velocity group is the BODY-frame v_B of the state; its
  // target is the guidance velocity rotated into the body frame each step (docs/rocket.md).
  control::VectorField r_group([](const auto& x, auto& s) {
    for (int i = 0; i < 3; ++i) s(i) = x(R::kPosition + i);
  });
  control::VectorField v_group([](const auto& x, auto& s) {
    for (int i = 0; i < 3; ++i) s(i) = x(R::kVelocity + i);
  });
  control::VectorField q_group([](const auto& x, auto& s) {
    for (int i = 0; i < 4; ++i) s(i) = x(R::kAttitude + i);
  });
  control::VectorField w_group([](const auto& x, auto& s) {
    for (int i = 0; i < 3; ++i) s(i) = x(R::kRate + i);
  });
  Eigen::Vector4d q_up(1.0, 0.0, 0.0, 0.0);
  std::vector<control::ClfSpec> out;
  out.push_back(spec("position", 2, 3, r_group, s.guidance.r_f, s.position, false));
  out.push_back(spec("velocity", 1, 3, v_group, s.guidance.v_f, s.velocity, false));
  out.push_back(spec("attitude", 2, 4, q_group, q_up, s.attitude, true));
  out.push_back(spec("rate", 1, 3, w_group, Eigen::Vector3d::Zero(), s.rate, false));
  return out;
}

std::vector<control::CbfSpec> rocket_cbfs(const RocketHoclbfSettings& s) {
  auto spec = [](std::string name, int m, control::ScalarField h, const RocketCbfTuning& t) {
    control::CbfSpec c;
    c.name = std::move(name);
    c.relative_degree = m;
    c.h = std::move(h);
    c.hoclbf.reward_k = t.reward;
    c.hoclbf.p_min_k = t.p_min;
    c.hoclbf.p_max_k = t.p_max;
    c.base.p_fixed_k = t.p_fixed;
    return c;
  };
  using R = Rocket6DoF;
  const double m_dry = s.vehicle.m_dry;
  const double w2 = s.vehicle.omega_max * s.vehicle.omega_max;
  const double k = cot_squared(s.vehicle.glide_slope);
  const double d = glide_slope_apex_depth(s.vehicle);  // apex below the pad (docs/rocket.md §1)
  std::vector<control::CbfSpec> out;
  // method.md §8.2. Dry mass: ḣ = −α‖T‖, the ‖T‖ atom enters with a negative coefficient in
  // a ≥ row, which Theorem 1 accepts (epigraph τ ≥ ‖T‖ is exact).
  out.push_back(spec("dry_mass", 1,
                     control::ScalarField([m_dry](const auto& x) { return x(R::kMass) - m_dry; }),
                     s.dry_mass));
  out.push_back(spec("rate_limit", 1, control::ScalarField([w2](const auto& x) {
                       const auto wx = x(R::kRate), wy = x(R::kRate + 1), wz = x(R::kRate + 2);
                       return w2 - (wx * wx + wy * wy + wz * wz);
                     }),
                     s.rate_limit));
  // γ = 90° is "no constraint" (method.md §8.2): h = z² would still restrict the descent.
  if (s.vehicle.glide_slope < std::numbers::pi / 2.0) {
    out.push_back(spec("glide_slope", 2, control::ScalarField([k, d](const auto& x) {
                         const auto rx = x(R::kPosition), ry = x(R::kPosition + 1),
                                    rz = x(R::kPosition + 2) + d;
                         return rz * rz - k * (rx * rx + ry * ry);
                       }),
                       s.glide_slope));
    // Off until the vehicle is inside the cone (RocketGuidanceSource, docs/rocket.md §1).
    out.back().active = false;
    // The state must be inside the invariant set of the step's class-K functions (linear:
    // ḣ + λ₁h ≥ 0 for the p̃ chosen; braking: ḣ + α₁(h) ≥ 0), or h crosses 0 through
    // feasible steps (docs/rocket.md §1, "Invariance row").
    out.back().hoclbf.invariance_row = true;
    // Robust margin (HOCLBF mode, like the braking form): ψ̇₁ + p̃ψ₁ ≥ 2‖M r̃‖ ā_d, so the row
    // holds for every unmodelled inertial acceleration of norm ≤ ā_d (docs/method.md §3.2).
    const double a_d = s.glide_slope.disturbance_accel;
    if (a_d > 0.0 && s.mode == control::Mode::Hoclbf) {
      const double gamma = s.vehicle.glide_slope;
      out.back().margin = [gamma, d, a_d](const Eigen::VectorXd& x) {
        return glide_slope_robust_margin(x.segment<3>(R::kPosition), gamma, d, a_d);
      };
    }
    // The braking class-K function is the HOCLBF mode's; the base controller keeps the
    // paper's linear HOCBF with its fixed p̃ (docs/rocket.md §1, "Braking HOCBF").
    if (s.glide_slope.braking > 0.0) {
      control::CbfSpec& c = out.back();
      if (s.mode == control::Mode::Hoclbf) {
        c.alpha1 = control::braking_class_k(s.glide_slope.braking, s.glide_slope.linear_rate);
        // Second stage α₂(ψ₁) = ψ₁ + ψ₁²/ψ_s: the decay rate p̃ near the boundary of the
        // invariant set, faster far inside it (docs/method.md §3.1, docs/rocket.md §1).
        const double psi_s = s.glide_slope.decay_scale;
        if (psi_s > 0.0)
          c.alpha2 = control::ClassK([psi_s](const math::Dual<double>& psi) {
            if (psi.v < 0.0) return psi;
            return psi + psi * psi / psi_s;
          });
        c.base.p_fixed_k.clear();  // unused in this mode; one coefficient
      } else {
        c.hoclbf.reward_k.clear();  // unused in base mode; two fixed coefficients
        c.hoclbf.p_min_k.clear();
        c.hoclbf.p_max_k.clear();
        c.hoclbf.p_min = 0.0;
        c.hoclbf.p_max = 1.0;
      }
    }
  }
  return out;
}

control::InputLimits rocket_input_limits(const Rocket6DoFParameters& p) {
  control::InputLimits L;
  // ‖T‖ ≤ T_max and cos δ_max ‖T‖ ≤ T_z (method.md §8.3), both second-order cones on T.
  // G = [I₃ 0] picks T out of u = (T, τ_roll).
  const Eigen::MatrixXd pick_T = Eigen::MatrixXd::Identity(3, Rocket6DoF::kInputDim);
  L.cones.push_back({"thrust_max", pick_T, Eigen::Vector3d::Zero(),
                     Eigen::RowVectorXd::Zero(Rocket6DoF::kInputDim), p.T_max});
  Eigen::RowVectorXd e_Tz = Eigen::RowVectorXd::Zero(Rocket6DoF::kInputDim);
  e_Tz(2) = 1.0;
  L.cones.push_back(
      {"gimbal", std::cos(p.gimbal_max) * pick_T, Eigen::Vector3d::Zero(), e_Tz, 0.0});
  // T_z ≥ T_min: the convex inner approximation of ‖T‖ ≥ T_min (method.md §8.3).
  L.box(2, p.T_min, std::numeric_limits<double>::infinity(), "thrust_z");
  // |τ_roll| ≤ τ_max (a zero limit is the box 0 ≤ τ ≤ 0: no roll control).
  L.box(Rocket6DoF::kRollTorque, -p.roll_torque_max, p.roll_torque_max, "roll_torque");
  return L;
}

namespace {

std::unique_ptr<RocketGuidanceSource> make_source(const RocketHoclbfSettings& settings,
                                                  const std::shared_ptr<RocketPlanProvider>& plan,
                                                  bool owner) {
  if (settings.guidance.law != RocketGuidanceLaw::Planned)
    return std::make_unique<RocketGuidanceSource>(settings);
  if (plan == nullptr)
    throw SetupError("rocket settings: guidance.law = planned needs a plan provider");
  return std::make_unique<RocketGuidanceSource>(settings, plan, owner);
}

}  // namespace

control::Controller make_rocket_controller(const RocketHoclbfSettings& settings,
                                           const Eigen::VectorXd& x_nominal,
                                           std::shared_ptr<RocketPlanProvider> plan) {
  validate(settings);
  const Rocket6DoF model(settings.vehicle);
  if (x_nominal.size() != Rocket6DoF::kStateDim)
    throw SetupError("rocket controller: x_nominal has size " + std::to_string(x_nominal.size()) +
                     ", expected 14");
  const control::ControllerSettings cs = rocket_controller_settings(settings, model, x_nominal);
  control::Controller c(rocket_system(model), rocket_clfs(settings), rocket_cbfs(settings),
                        rocket_input_limits(settings.vehicle), cs, x_nominal);
  c.set_reference_source(make_source(settings, plan, true));
  c.reset(x_nominal);
  return c;
}

std::vector<control::Controller> make_rocket_fallbacks(const RocketHoclbfSettings& settings,
                                                       const Eigen::VectorXd& x_nominal,
                                                       std::shared_ptr<RocketPlanProvider> plan) {
  validate(settings);
  std::vector<control::Controller> out;
  if (!settings.fallback.enabled) return out;
  if (x_nominal.size() != Rocket6DoF::kStateDim)
    throw SetupError("rocket fallback: x_nominal has size " + std::to_string(x_nominal.size()) +
                     ", expected 14");
  const Rocket6DoF model(settings.vehicle);
  const Eigen::Index m_u = Rocket6DoF::kInputDim;
  const control::ControllerSettings cs = rocket_controller_settings(settings, model, x_nominal);
  // Level 1: the primary program with the glide-slope row softened (no row, no level 1).
  std::vector<control::CbfSpec> cbfs = rocket_cbfs(settings);
  if (cbfs.size() > static_cast<std::size_t>(kRocketCbfGlideSlope)) {
    cbfs[kRocketCbfGlideSlope].slack_weight = settings.fallback.slack_weight;
    out.emplace_back(rocket_system(model), rocket_clfs(settings), std::move(cbfs),
                     rocket_input_limits(settings.vehicle), cs, x_nominal);
  }
  // Level 2: min ‖T − T_ref‖² over the thrust limits alone: never zero thrust (T_z ≥ T_min).
  control::ControllerSettings limits_only = cs;
  limits_only.mode = control::Mode::Base;
  limits_only.H = Eigen::MatrixXd::Zero(m_u, m_u);
  // Every input entry tracked: the thrust toward the guidance reference, τ_roll toward 0.
  limits_only.W = Eigen::MatrixXd::Identity(m_u, m_u);
  out.emplace_back(rocket_system(model), std::vector<control::ClfSpec>{},
                   std::vector<control::CbfSpec>{}, rocket_input_limits(settings.vehicle),
                   limits_only, x_nominal);
  for (control::Controller& c : out) {
    c.set_reference_source(make_source(settings, plan, false));
    c.reset(x_nominal);
  }
  return out;
}

const RocketGuidanceSource* rocket_guidance_source(const control::Controller& c) noexcept {
  return dynamic_cast<const RocketGuidanceSource*>(c.reference_source());
}

bool inside_glide_slope(const Eigen::Vector3d& r, const Rocket6DoFParameters& p) noexcept {
  return r(2) > 0.0 && glide_slope_h(r, p) >= 0.0;
}

RocketViability rocket_viability(const Rocket6DoFParameters& p, const Eigen::VectorXd& x0) {
  using R = Rocket6DoF;
  RocketViability v;
  if (!(p.glide_slope < std::numbers::pi / 2.0) || x0.size() != R::kStateDim) return v;
  const Eigen::Vector3d r = x0.segment<3>(R::kPosition);
  if (!inside_glide_slope(r, p)) return v;
  v.checked = true;
  const Eigen::Vector3d v_I = math::dcm(x0.segment<4>(R::kAttitude)) * x0.segment<3>(R::kVelocity);
  // Azimuth of the nearest wall generator; on the axis, the one the velocity heads for.
  Eigen::Vector2d dir = r.head<2>();
  if (dir.norm() < 1e-12) dir = v_I.head<2>();
  if (dir.norm() < 1e-12) dir = Eigen::Vector2d(1.0, 0.0);
  dir.normalize();
  const double cg = std::cos(p.glide_slope), sg = std::sin(p.glide_slope);
  const Eigen::Vector3d n(-cg * dir(0), -cg * dir(1), sg);  // inward normal of the wall
  const Eigen::Vector3d apex(0.0, 0.0, -glide_slope_apex_depth(p));
  v.wall_distance = n.dot(r - apex);
  v.closing_speed = -n.dot(v_I);
  const double inf = std::numeric_limits<double>::infinity();
  if (!(v.closing_speed > 0.0)) {
    v.time_to_wall = inf;
    v.braking = p.T_max / x0(R::kMass) + n.dot(p.g_I);
    v.margin = v.wall_distance;
    return v;
  }
  v.time_to_wall = v.wall_distance / v.closing_speed;
  const double m_low = std::max(p.m_dry, x0(R::kMass) - p.alpha * p.T_max * v.time_to_wall);
  v.braking = p.T_max / m_low + n.dot(p.g_I);
  if (!(v.braking > 0.0)) {
    v.time_to_stop = inf;
    v.margin = -inf;
    return v;
  }
  v.time_to_stop = v.closing_speed / v.braking;
  v.margin = v.wall_distance - v.closing_speed * v.closing_speed / (2.0 * v.braking);
  return v;
}

RocketGuidanceSource::RocketGuidanceSource(const RocketHoclbfSettings& settings)
    : settings_(settings) {
  target3_ = Eigen::VectorXd::Zero(3);
  target4_ = Eigen::VectorXd::Zero(4);
  u_ref_ = Eigen::VectorXd::Zero(Rocket6DoF::kInputDim);
  g_.v_d.setZero();
  g_.a_cmd.setZero();
  g_.thrust_I.setZero();
  g_.q_d = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);
  g_.omega_d.setZero();
  g_.thrust_B.setZero();
}

RocketGuidanceSource::RocketGuidanceSource(const RocketHoclbfSettings& settings,
                                           std::shared_ptr<RocketPlanProvider> plan, bool owner)
    : RocketGuidanceSource(settings) {
  plan_ = std::move(plan);
  plan_owner_ = owner;
}

void RocketGuidanceSource::prepare(double t, const Eigen::VectorXd& x) noexcept {
  if (plan_ != nullptr && plan_owner_) plan_->prepare(t, x);
}

void RocketGuidanceSource::reset(const Eigen::VectorXd& x0, control::Controller& c) noexcept {
  zem_weight_max_ = 1.0;
  terminal_waited_ = 0.0;
  has_last_t_ = false;
  if (plan_ != nullptr && plan_owner_) plan_->reset(x0);
  if (c.cbfs().size() <= static_cast<std::size_t>(kRocketCbfGlideSlope)) return;
  const bool inside = x0.size() == Rocket6DoF::kStateDim &&
                      inside_glide_slope(x0.segment<3>(Rocket6DoF::kPosition), settings_.vehicle);
  c.set_cbf_active(kRocketCbfGlideSlope, inside);
}

void RocketGuidanceSource::update(double t, const Eigen::VectorXd& x,
                                  control::Controller& c) noexcept {
  using R = Rocket6DoF;
  if (c.cbfs().size() > static_cast<std::size_t>(kRocketCbfGlideSlope) &&
      !c.cbf_active(kRocketCbfGlideSlope) &&
      inside_glide_slope(x.segment<3>(R::kPosition), settings_.vehicle))
    c.set_cbf_active(kRocketCbfGlideSlope, true);
  // The terminal gate's held time: the hold it asked for over the last step (never given back,
  // so the bound counts every wait since reset).
  if (has_last_t_ && t > last_t_) terminal_waited_ += g_.terminal_hold * (t - last_t_);
  last_t_ = t;
  has_last_t_ = true;
  const bool planned = settings_.guidance.law == RocketGuidanceLaw::Planned && plan_ != nullptr &&
                       plan_->sample(t, sample_);
  rocket_guidance(settings_, x, g_, zem_weight_max_, terminal_waited_,
                  planned ? &sample_ : nullptr);
  if (settings_.guidance.law == RocketGuidanceLaw::ZemZev) zem_weight_max_ = g_.zem_weight;
  const Eigen::Matrix3d c_bi = math::dcm(x.segment<4>(R::kAttitude)).transpose();
  target3_ = c_bi * g_.v_d;
  c.set_target(kRocketClfVelocity, target3_);
  target4_ = g_.q_d;
  c.set_target(kRocketClfAttitude, target4_);
  target3_ = g_.omega_d;
  c.set_target(kRocketClfRate, target3_);
  u_ref_.head<3>() = g_.thrust_B;
  u_ref_(R::kRollTorque) = 0.0;
  c.set_reference_input(u_ref_);
}

namespace {

// The energy-optimal thrust acceleration over [0, T] (docs/rocket.md §3.2): with
// ZEM = r_f − (r + vT + gT²/2) and ZEV = v_f − (v + gT), a(0) = 6 ZEM/T² − 2 ZEV/T and
// a(T) = −6 ZEM/T² + 4 ZEV/T (the minimum of ∫‖a‖² with the double integrator's Gramian).
void zem_zev_endpoints(const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                       const Eigen::Vector3d& r_f, const Eigen::Vector3d& v_f,
                       const Eigen::Vector3d& g, double T, Eigen::Vector3d& a0,
                       Eigen::Vector3d& aT) noexcept {
  const Eigen::Vector3d zem = r_f - (r + v * T + 0.5 * T * T * g);
  const Eigen::Vector3d zev = v_f - (v + g * T);
  a0 = (6.0 / (T * T)) * zem - (2.0 / T) * zev;
  aT = (-6.0 / (T * T)) * zem + (4.0 / T) * zev;
}

bool thrust_acceleration_ok(const Eigen::Vector3d& a, const ZemZevLimits& L) noexcept {
  const double n = a.norm();
  return n <= L.a_limit && a(2) >= L.a_z_min && a(2) >= std::cos(L.tilt_max) * n;
}

}  // namespace

ZemZevPlan zem_zev_plan(const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& r_f, const Eigen::Vector3d& v_f,
                        const Eigen::Vector3d& g, const ZemZevLimits& L) noexcept {
  ZemZevPlan plan;
  Eigen::Vector3d a0, aT;
  auto ok = [&](double T) {
    zem_zev_endpoints(r, v, r_f, v_f, g, T, a0, aT);
    return thrust_acceleration_ok(a0, L) && thrust_acceleration_ok(aT, L);
  };
  // Geometric scan for the first feasible time to go (the feasible set need not be an
  // interval), then bisection between it and the infeasible grid point before it.
  constexpr int kScan = 64, kBisect = 40;
  const double ratio = std::pow(L.t_go_max / L.t_go_min, 1.0 / (kScan - 1));
  double lo = 0.0, hi = 0.0, T = L.t_go_min;
  for (int i = 0; i < kScan; ++i, T *= ratio) {
    if (ok(T)) {
      hi = T;
      break;
    }
    lo = T;
  }
  if (hi == 0.0) {
    zem_zev_endpoints(r, v, r_f, v_f, g, L.t_go_max, plan.a_now, plan.a_end);
    plan.t_go = L.t_go_max;
    return plan;
  }
  if (lo > 0.0)
    for (int i = 0; i < kBisect; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ok(mid) ? hi : lo) = mid;
    }
  zem_zev_endpoints(r, v, r_f, v_f, g, hi, plan.a_now, plan.a_end);
  plan.t_go = hi;
  plan.feasible = true;
  return plan;
}

namespace {

// s·w of the terminal gate with its free thresholds scaled by `widen` (docs/rocket.md §3).
double terminal_hold(const RocketTerminalGate& gate, const Eigen::Vector3d& r_f,
                     const Eigen::VectorXd& x, double widen) noexcept {
  using R = Rocket6DoF;
  if (!(gate.altitude > 0.0)) return 0.0;
  // Fade-in with the height above the pad: none above 2 z_t, full below z_t.
  const double height = x(R::kPosition + 2) - r_f(2);
  const double w = std::clamp(2.0 - height / gate.altitude, 0.0, 1.0);
  if (w == 0.0) return 0.0;
  // How far the vehicle is from settled, in units of the gate's rate and tilt: free descent
  // up to 1, a hold from 2 (the landing rule's thresholds with the default gate).
  // The tilt as the landing rule measures it (models::rocket_touchdown).
  const double tilt = math::tilt_angle(x.segment<4>(R::kAttitude));
  const double sigma = std::max(x.segment<3>(R::kRate).norm() / gate.rate, tilt / gate.tilt);
  return w * std::clamp(sigma / widen - 1.0, 0.0, 1.0);
}

// β of the wait's decay after `waited` of held time: 0 up to T_w, 1 from 2 T_w.
double terminal_decay(const RocketTerminalGate& gate, double waited) noexcept {
  if (!(gate.wait > 0.0)) return 0.0;
  return std::clamp(waited / gate.wait - 1.0, 0.0, 1.0);
}

}  // namespace

double rocket_terminal_gate(const RocketTerminalGate& gate, const Eigen::Vector3d& r_f,
                            const Eigen::VectorXd& x, double waited) noexcept {
  // Past T_w of waiting the gate relaxes toward the landing rule (free thresholds × (1 + β))
  // and lets go (hold × (1 − β)): a vehicle the gusts keep rocking touches down while it is
  // within the rule rather than hovering until its fuel or the time runs out.
  const double beta = terminal_decay(gate, waited);
  if (beta >= 1.0) return 0.0;
  return (1.0 - beta) * terminal_hold(gate, r_f, x, 1.0 + beta);
}

void rocket_guidance(const RocketHoclbfSettings& s, const Eigen::VectorXd& x,
                     RocketGuidanceOutput& out, double zem_weight_max, double terminal_waited,
                     const RocketPlanSample* plan) noexcept {
  using R = Rocket6DoF;
  const RocketGuidance& G = s.guidance;
  const Rocket6DoFParameters& P = s.vehicle;
  const double m = x(R::kMass);
  const Eigen::Vector3d r = x.segment<3>(R::kPosition);
  const Eigen::Vector4d q = x.segment<4>(R::kAttitude);
  const Eigen::Matrix3d c_ib = math::dcm(q);
  const Eigen::Vector3d v_I = c_ib * x.segment<3>(R::kVelocity);
  const Eigen::Vector3d e = r - G.r_f;
  // Desired velocity field: converge horizontally and vertically (docs/rocket.md §3.1).
  Eigen::Vector2d v_xy = -G.k_xy * e.head<2>();
  saturate(v_xy, G.v_xy_max);
  const double above = e(2) - G.descent_cone * e.head<2>().norm();
  const double v_z = std::clamp(-G.k_z * above, -G.v_z_max, G.v_z_max);
  out.v_d = G.v_f + Eigen::Vector3d(v_xy(0), v_xy(1), v_z);
  // Terminal gate: near the pad the descent waits, holding z_t, while the vehicle still
  // rocks, for a bounded time (docs/rocket.md §3).
  out.terminal_hold = terminal_hold(s.terminal, G.r_f, x, 1.0);
  out.terminal_gate = rocket_terminal_gate(s.terminal, G.r_f, x, terminal_waited);
  if (out.terminal_gate > 0.0) {
    const double hold = -G.k_z * (e(2) - s.terminal.altitude);
    out.v_d(2) = (1.0 - out.terminal_gate) * out.v_d(2) + out.terminal_gate * hold;
  }
  out.a_cmd = G.k_v * (out.v_d - v_I);
  saturate(out.a_cmd, G.a_max);
  out.t_go = 0.0;
  out.zem_weight = 0.0;
  out.planned = plan != nullptr;
  if (plan != nullptr) {
    // Plan tracking (docs/rocket.md §3.3): the plan's velocity with a position correction
    // (the terminal gate's hold blended in as for the field), its attitude and body thrust
    // — a 6-DoF plan turns the vehicle with the gimbal, so its inertial thrust direction is
    // no attitude target — and a velocity feedback that tilts the plan's thrust axis.
    out.v_d = plan->v + G.plan_k_r * (plan->r - r);
    if (out.terminal_gate > 0.0) {
      const double hold = -G.k_z * (e(2) - s.terminal.altitude);
      out.v_d(2) = (1.0 - out.terminal_gate) * out.v_d(2) + out.terminal_gate * hold;
    }
    Eigen::Vector3d feedback = G.k_v * (out.v_d - v_I);
    saturate(feedback, G.a_max);
    out.a_cmd = plan->thrust_I / plan->m + P.g_I + feedback;
    const Eigen::Matrix3d c_plan = math::dcm(plan->q);
    // Tilt limited as for the field (tilt_max; the plan's own limit should lie below it):
    // where the plan coasts at low thrust the feedback alone would set the direction.
    out.omega_d =
        plan->omega + limit_thrust_and_target_attitude(
                          plan->thrust_B.norm() * c_plan.col(2) + m * feedback, q, G, P, out);
    out.omega_d(2) = 0.0;
    saturate(out.omega_d, G.omega_fraction * P.omega_max);
    const double fb_z = (c_ib.transpose() * (m * feedback))(2);
    out.thrust_B = plan->thrust_B * (m / plan->m);
    out.thrust_B(2) = std::clamp(out.thrust_B(2) + fb_z, P.T_min, P.T_max);
    return;
  } else if (G.law == RocketGuidanceLaw::ZemZev) {
    // ZEM/ZEV (docs/rocket.md §3.2) far from the pad: the plan's current thrust acceleration
    // plus gravity, with the velocity target it implies through the field's relation
    // a = k_v (v_d − v). Its gains grow as 1/t_go², faster than the attitude loop can tilt
    // the thrust, so below 2 t_go_min it hands over to the field, which descends at v_f in
    // finite time; the blend is linear in t_go between t_go_min and 2 t_go_min and, through
    // zem_weight_max, never given back (a disturbance the plan does not know about must not
    // hold the vehicle in the blend).
    ZemZevLimits L;
    L.a_limit = G.zem_thrust_fraction * P.T_max / m;
    L.a_z_min = P.T_min / m;
    L.tilt_max = G.tilt_max;
    L.t_go_min = G.zem_t_go_min;
    L.t_go_max = G.zem_t_go_max;
    const ZemZevPlan plan = zem_zev_plan(r, v_I, G.r_f, G.v_f, P.g_I, L);
    const double w =
        std::min(std::clamp(plan.t_go / G.zem_t_go_min - 1.0, 0.0, 1.0), zem_weight_max);
    out.t_go = plan.t_go;
    out.zem_weight = w;
    const Eigen::Vector3d a_zem = plan.a_now + P.g_I;
    out.a_cmd = w * a_zem + (1.0 - w) * out.a_cmd;
    out.v_d = w * (v_I + a_zem / G.k_v) + (1.0 - w) * out.v_d;
  }
  // Desired thrust m(a − g), limited, and the attitude target along it.
  out.omega_d = limit_thrust_and_target_attitude(m * (out.a_cmd - P.g_I), q, G, P, out);
  out.omega_d(2) = 0.0;  // null the roll rate with the roll torque (docs/rocket.md §3)
  saturate(out.omega_d, G.omega_fraction * P.omega_max);
  // Thrust reference along the CURRENT body z only: a lateral (gimbal) reference would
  // torque the vehicle away from the direction it should tilt to (for translation the
  // gimbal is non-minimum-phase); tilting is the attitude/rate CLFs' job.
  const double along_z = (c_ib.transpose() * out.thrust_I)(2);
  out.thrust_B = Eigen::Vector3d(0.0, 0.0, std::clamp(along_z, P.T_min, P.T_max));
}

}  // namespace hoclbf::models
