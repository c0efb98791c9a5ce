// hoclbf::models::Rocket6DoF — the 6-DoF powered-descent rocket of docs/method.md §8,
// in the augmented-affine form ẋ = f(x) + B(x)·w, w = (T_B, τ_roll, ‖T_B‖) ∈ ℝ⁵ (method.md §1).
//
// State x = (m, r_I, v_B, q, ω_B) ∈ ℝ¹⁴ (indices kMass, kPosition, kVelocity, kAttitude,
// kRate), input u = (T_B, τ_roll) ∈ ℝ⁴: the body-frame thrust of the gimballed main engine and
// the reaction-control roll torque about body z, |τ_roll| ≤ roll_torque_max (kThrust,
// kRollTorque). Inertial frame z-up; q scalar-first Hamilton,
// body → inertial (math/quaternion.hpp). Every function is a template on the scalar, so the
// controller differentiates it with nested forward-mode duals; only + − * / and sqrt (by
// argument-dependent lookup) are used, with no branches on values.
//
// Usage:
//   hoclbf::models::Rocket6DoF rocket;                        // Szmuk nondimensional set
//   auto x = Rocket6DoF::make_state(2.0, r0, v0_B, q0, w0);    // 14-vector
//   Eigen::Matrix<double, 14, 1> f;  Eigen::Matrix<double, 14, 5> B;
//   rocket.drift(x, f);  rocket.input_matrix(x, B);            // ẋ = f + B (T, τ_roll, ‖T‖)
//   Eigen::Vector4d u;  u << T_B, tau_roll;
//   Eigen::Matrix<double, 14, 1> x_dot = rocket.dynamics(x, u);     // for simulation
//
// drift()/input_matrix() write into presized outputs (fixed 14 / 14×5, or dynamic of that
// size, as control::System::from_model passes them) and allocate nothing. The ‖T‖ column
// carries the mass flow −α‖T‖; it is the SOC atom (epigraph t ≥ ‖T‖) of the dry-mass CBF.
// The roll torque does not enter ṁ: reaction-control propellant is a separate, small system
// (docs/rocket.md), and the dry-mass floor guards the main-engine propellant.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "hoclbf/math/quaternion.hpp"

namespace hoclbf::models {

/// Physical parameters and limits. Defaults: the nondimensional set of Szmuk & Açıkmeşe
/// 2018 converted to z-up (docs/method.md §8, docs/reference-values.md). Angles in radians.
struct Rocket6DoFParameters {
  Eigen::Vector3d g_I{0.0, 0.0, -1.0};  ///< gravity, inertial frame
  double alpha = 0.01;                  ///< mass flow per unit thrust, ṁ = −α‖T‖
  double m_dry = 1.0;                   ///< dry mass (dry-mass CBF floor)
  double m_wet = 2.0;                   ///< wet (initial, full) mass
  Eigen::Matrix3d J = 0.01 * Eigen::Matrix3d::Identity();  ///< inertia, body frame
  Eigen::Vector3d r_T{0.0, 0.0, -0.01};                 ///< thrust point from the CoM, body frame
  double T_min = 0.3;                                   ///< lower thrust bound (on T_z, §8.3)
  double T_max = 5.0;                                   ///< upper bound on ‖T‖
  double gimbal_max = 20.0 * std::numbers::pi / 180.0;  ///< δ_max: cos δ_max ‖T‖ ≤ T_z
  double omega_max = 60.0 * std::numbers::pi / 180.0;   ///< ‖ω‖ ≤ ω_max (rad per time unit)
  /// Glide-slope cone half-angle from vertical, γ ∈ (0, π/2]; π/2 = no constraint (§8.2).
  /// Default 70° = the published 20° from horizontal.
  double glide_slope = 70.0 * std::numbers::pi / 180.0;
  /// R_g ≥ 0: radius of the circle in which the glide-slope cone meets the pad's plane
  /// (docs/rocket.md §1 "Glide-slope apex below the pad"): the apex lies
  /// d = R_g·cot γ below the pad, h = (z + d)² − cot²γ ρ². 0: the apex at the pad (method.md
  /// §8.2 as published). Default 0.2 = 0.4 × the default pad radius (a rocket scenario's
  /// default is 0.4 × its own [model.landing] pad_radius), so every touchdown that keeps the
  /// glide slope is on the pad.
  double glide_slope_ground_radius = 0.2;
  /// τ_max: |τ_roll| ≤ τ_max, the reaction-control roll torque about body z (0: no roll
  /// control, the box 0 ≤ τ ≤ 0). Default 2e-3: with J_zz = 0.01 the roll acceleration is at
  /// most 0.2 rad/UT², so a roll rate of 0.1 is nulled in 2 time units at a quarter of the
  /// limit (0.5 at full), while the torque stays under a third of what the gimbal gives at
  /// hover (‖r_T‖ m g sin δ_max ≈ 6.8e-3) — a small RCS, as landers carry (docs/rocket.md).
  double roll_torque_max = 2e-3;
};

/// Checks every field; throws std::invalid_argument naming the field (and index) and value.
inline void validate(const Rocket6DoFParameters& p);

/// d = R_g·cot γ, the depth of the glide-slope cone's apex below the pad (0 for γ = 90°,
/// which has no cone, or R_g = 0).
inline double glide_slope_apex_depth(const Rocket6DoFParameters& p) noexcept {
  if (!(p.glide_slope < std::numbers::pi / 2.0) || !(p.glide_slope_ground_radius > 0.0)) return 0.0;
  return p.glide_slope_ground_radius / std::tan(p.glide_slope);
}

class Rocket6DoF {
 public:
  static constexpr int kStateDim = 14;
  static constexpr int kInputDim = 4;           ///< u = (T_x, T_y, T_z, τ_roll)
  static constexpr int kAugmentedInputDim = 5;  ///< w = (T_x, T_y, T_z, τ_roll, ‖T‖)
  static constexpr int kThrust = 0;             ///< u.segment<3>(kThrust) = T_B
  static constexpr int kRollTorque = 3;         ///< u(kRollTorque) = τ_roll
  // State layout x = (m, r_I, v_B, q, ω_B).
  static constexpr int kMass = 0;
  static constexpr int kPosition = 1;
  static constexpr int kVelocity = 4;
  static constexpr int kAttitude = 7;
  static constexpr int kRate = 11;
  static constexpr int kThrustNormColumn = 4;  ///< column of B multiplying ‖T‖

  template <class S>
  using State = Eigen::Matrix<S, kStateDim, 1>;
  template <class S>
  using InputMatrix = Eigen::Matrix<S, kStateDim, kAugmentedInputDim>;
  template <class S>
  using AugmentedInput = Eigen::Matrix<S, kAugmentedInputDim, 1>;
  template <class S>
  using Input = Eigen::Matrix<S, kInputDim, 1>;

  /// Validates the parameters (std::invalid_argument naming the field) and precomputes J⁻¹.
  explicit Rocket6DoF(const Rocket6DoFParameters& params = {}) : params_(params) {
    validate(params_);
    J_inv_ = params_.J.inverse();
    J_inv_r_T_skew_ = J_inv_ * math::skew(params_.r_T);
    J_inv_e_z_ = J_inv_.col(2);
  }

  const Rocket6DoFParameters& parameters() const noexcept { return params_; }
  const Eigen::Matrix3d& inertia_inverse() const noexcept { return J_inv_; }

  /// Drift f(x) (method.md §8 with T = 0):
  ///   ṁ = 0,  ṙ_I = C_IB v_B,  v̇_B = C_BI g_I − ω × v_B,  q̇ = ½ Ξ(q) ω,
  ///   ω̇ = −J⁻¹ (ω × J ω).
  template <class DX, class DF>
  void drift(const Eigen::MatrixBase<DX>& x, Eigen::MatrixBase<DF>& f_out) const {
    using S = typename DX::Scalar;
    check_sizes<DX, DF>(x, f_out);
    auto& f = f_out.derived();
    const auto v = x.template segment<3>(kVelocity);
    const auto q = x.template segment<4>(kAttitude);
    const auto w = x.template segment<3>(kRate);
    const math::Mat3<S> c_ib = math::dcm(q);
    const math::Vec3<S> g = params_.g_I.template cast<S>();
    const math::Mat3<S> J = params_.J.template cast<S>();
    const math::Mat3<S> J_inv = J_inv_.template cast<S>();
    const math::Vec3<S> w_cross_v = cross(w, v);
    const math::Vec3<S> Jw = J * w;
    const math::Vec3<S> gyro = cross(w, Jw);
    f(kMass) = S(0);
    f.template segment<3>(kPosition) = c_ib * v;
    f.template segment<3>(kVelocity) = c_ib.transpose() * g - w_cross_v;
    f.template segment<4>(kAttitude) = (math::xi(q) * w) * S(0.5);
    f.template segment<3>(kRate) = -(J_inv * gyro);
  }

  /// B(x), 14×5, columns for w = (T_B, τ_roll, ‖T_B‖) (method.md §8):
  ///   v̇_B += T/m,  ω̇ += J⁻¹ ([r_T×] T + e_z τ_roll),  ṁ += −α ‖T‖;  every other entry zero.
  template <class DX, class DB>
  void input_matrix(const Eigen::MatrixBase<DX>& x, Eigen::MatrixBase<DB>& B_out) const {
    using S = typename DX::Scalar;
    static_assert(DB::RowsAtCompileTime == kStateDim || DB::RowsAtCompileTime == Eigen::Dynamic);
    static_assert(DB::ColsAtCompileTime == kAugmentedInputDim ||
                  DB::ColsAtCompileTime == Eigen::Dynamic);
    static_assert(std::is_same_v<S, typename DB::Scalar>, "x and B need the same scalar");
    eigen_assert(x.size() == kStateDim && B_out.rows() == kStateDim &&
                 B_out.cols() == kAugmentedInputDim);
    auto& B = B_out.derived();
    B.setConstant(S(0));
    const S inv_m = S(1) / x(kMass);
    for (int i = 0; i < 3; ++i) B(kVelocity + i, i) = inv_m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) B(kRate + i, kThrust + j) = S(J_inv_r_T_skew_(i, j));
    for (int i = 0; i < 3; ++i) B(kRate + i, kRollTorque) = S(J_inv_e_z_(i));
    B(kMass, kThrustNormColumn) = S(-params_.alpha);
  }

  /// w(u) = (T, τ_roll, ‖T‖) for u = (T, τ_roll). The norm goes through ADL sqrt; its
  /// derivative is undefined at T = 0.
  template <class DU>
  static AugmentedInput<typename DU::Scalar> augmented_input(const Eigen::MatrixBase<DU>& u) {
    using S = typename DU::Scalar;
    using std::sqrt;
    check_input_size(u);
    AugmentedInput<S> w;
    w << u(0), u(1), u(2), u(kRollTorque), sqrt(u(0) * u(0) + u(1) * u(1) + u(2) * u(2));
    return w;
  }

  /// ẋ = f(x) + B(x) w(u), u = (T_B, τ_roll), written out without forming B (the simulator's
  /// right-hand side).
  template <class DX, class DU, class DF>
  void dynamics(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DU>& u,
                Eigen::MatrixBase<DF>& x_dot_out) const {
    using S = typename DX::Scalar;
    static_assert(std::is_same_v<S, typename DU::Scalar>, "x and u need the same scalar");
    drift(x, x_dot_out);
    auto& x_dot = x_dot_out.derived();
    const AugmentedInput<S> w = augmented_input(u);
    const math::Vec3<S> thrust = w.template head<3>();
    const S tau = w(kRollTorque);
    x_dot(kMass) = x_dot(kMass) - S(params_.alpha) * w(kThrustNormColumn);
    x_dot.template segment<3>(kVelocity) += thrust / x(kMass);
    x_dot.template segment<3>(kRate) +=
        J_inv_r_T_skew_.template cast<S>() * thrust + J_inv_e_z_.template cast<S>() * tau;
  }

  // Value-returning forms (fixed size, no allocation).
  template <class DX>
  State<typename DX::Scalar> drift(const Eigen::MatrixBase<DX>& x) const {
    State<typename DX::Scalar> f;
    drift(x, f);
    return f;
  }
  template <class DX>
  InputMatrix<typename DX::Scalar> input_matrix(const Eigen::MatrixBase<DX>& x) const {
    InputMatrix<typename DX::Scalar> B;
    input_matrix(x, B);
    return B;
  }
  template <class DX, class DU>
  State<typename DX::Scalar> dynamics(const Eigen::MatrixBase<DX>& x,
                                      const Eigen::MatrixBase<DU>& u) const {
    State<typename DX::Scalar> x_dot;
    dynamics(x, u, x_dot);
    return x_dot;
  }

  /// u = (T_B, τ_roll).
  static Input<double> make_input(const Eigen::Vector3d& T_B, double tau_roll = 0.0) {
    Input<double> u;
    u << T_B, tau_roll;
    return u;
  }

  /// The thrust that cancels gravity at state x: T_B = −m C_BI(q) g_I (hover, v̇ = 0 at v = 0).
  template <class DX>
  math::Vec3<typename DX::Scalar> hover_thrust(const Eigen::MatrixBase<DX>& x) const {
    using S = typename DX::Scalar;
    const math::Mat3<S> c_ib = math::dcm(x.template segment<4>(kAttitude));
    return -(c_ib.transpose() * params_.g_I.template cast<S>()) * x(kMass);
  }
  /// The hover input u = (hover_thrust(x), 0): gravity cancelled, no roll torque.
  Input<double> hover_input(const State<double>& x) const { return make_input(hover_thrust(x)); }

  /// Assembles x = (m, r_I, v_B, q, ω_B).
  static State<double> make_state(double m, const Eigen::Vector3d& r_I, const Eigen::Vector3d& v_B,
                                  const Eigen::Vector4d& q, const Eigen::Vector3d& omega_B) {
    State<double> x;
    x << m, r_I, v_B, q, omega_B;
    return x;
  }

  /// External disturbance d = (F_I, τ_B) ∈ ℝ⁶ added to ẋ: a force in the inertial frame
  /// (wind, gusts) and a torque in the body frame: v̇_B += C_BI F_I / m, ω̇ += J⁻¹ τ_B.
  template <class DX, class DD, class DF>
  void add_disturbance(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DD>& d,
                       Eigen::MatrixBase<DF>& x_dot_out) const {
    auto& x_dot = x_dot_out.derived();
    const Eigen::Matrix3d c_ib = math::dcm(Eigen::Vector4d(x.template segment<4>(kAttitude)));
    const Eigen::Vector3d F_I = d.template head<3>();
    const Eigen::Vector3d tau_B = d.template segment<3>(3);
    x_dot.template segment<3>(kVelocity) += (c_ib.transpose() * F_I) / x(kMass);
    x_dot.template segment<3>(kRate) += J_inv_ * tau_B;
  }
  /// The simulator's projection after each control period (renormalise_attitude).
  template <class DX>
  void project_state(Eigen::MatrixBase<DX>& x) const {
    normalise_attitude(x);
  }

  /// Renormalises the attitude block in place. q̇ = ½Ξω keeps ‖q‖ constant exactly
  /// (qᵀΞ = 0), but an integrator drifts off the unit sphere slowly; the simulator calls
  /// this after each propagation step. Returns |‖q‖ − 1| before the correction.
  template <class DX>
  static double normalise_attitude(Eigen::MatrixBase<DX>& x) {
    auto q = x.template segment<4>(kAttitude);
    const double norm = q.norm();
    q /= norm;
    return std::abs(norm - 1.0);
  }

 private:
  template <class A, class B>
  static math::Vec3<typename A::Scalar> cross(const Eigen::MatrixBase<A>& a,
                                              const Eigen::MatrixBase<B>& b) {
    math::Vec3<typename A::Scalar> c;
    c << a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0);
    return c;
  }

  template <class DU>
  static void check_input_size(const Eigen::MatrixBase<DU>& u) {
    static_assert(DU::ColsAtCompileTime == 1);
    static_assert(DU::RowsAtCompileTime == kInputDim || DU::RowsAtCompileTime == Eigen::Dynamic,
                  "the rocket's input is u = (T_B, tau_roll), 4 entries");
    eigen_assert(u.size() == kInputDim);
    (void)u;
  }

  template <class DX, class DF>
  static void check_sizes(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DF>& f) {
    static_assert(DX::ColsAtCompileTime == 1 && DF::ColsAtCompileTime == 1);
    static_assert(DX::RowsAtCompileTime == kStateDim || DX::RowsAtCompileTime == Eigen::Dynamic);
    static_assert(DF::RowsAtCompileTime == kStateDim || DF::RowsAtCompileTime == Eigen::Dynamic);
    static_assert(std::is_same_v<typename DX::Scalar, typename DF::Scalar>,
                  "x and its derivative need the same scalar");
    eigen_assert(x.size() == kStateDim && f.size() == kStateDim);
    (void)x;
    (void)f;
  }

  Rocket6DoFParameters params_;
  Eigen::Matrix3d J_inv_;
  Eigen::Matrix3d J_inv_r_T_skew_;  // J⁻¹ [r_T×]: the torque column block of B
  Eigen::Vector3d J_inv_e_z_;       // J⁻¹ e_z: the roll-torque column of B
};

inline void validate(const Rocket6DoFParameters& p) {
  const auto fail = [](const std::string& field, const std::string& value, const std::string& why) {
    throw std::invalid_argument("Rocket6DoFParameters." + field + " = " + value + ": " + why);
  };
  const auto num = [](double v) {  // shortest text that reads back as the same double
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, res.ptr);
  };
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(p.g_I(i)))
      fail("g_I(" + std::to_string(i) + ")", num(p.g_I(i)), "must be finite");
    if (!std::isfinite(p.r_T(i)))
      fail("r_T(" + std::to_string(i) + ")", num(p.r_T(i)), "must be finite");
    for (int j = 0; j < 3; ++j) {
      const std::string ij = "J(" + std::to_string(i) + "," + std::to_string(j) + ")";
      if (!std::isfinite(p.J(i, j))) fail(ij, num(p.J(i, j)), "must be finite");
      if (std::abs(p.J(i, j) - p.J(j, i)) > 1e-12 * p.J.cwiseAbs().maxCoeff())
        fail(ij, num(p.J(i, j)),
             "J must be symmetric, but J(" + std::to_string(j) + "," + std::to_string(i) +
                 ") = " + num(p.J(j, i)));
    }
  }
  if (Eigen::LLT<Eigen::Matrix3d>(p.J).info() != Eigen::Success)
    fail("J", "[diag " + num(p.J(0, 0)) + ", " + num(p.J(1, 1)) + ", " + num(p.J(2, 2)) + "]",
         "must be positive definite");
  if (!(std::isfinite(p.alpha) && p.alpha >= 0.0)) fail("alpha", num(p.alpha), "must be >= 0");
  if (!(std::isfinite(p.m_dry) && p.m_dry > 0.0)) fail("m_dry", num(p.m_dry), "must be > 0");
  if (!(std::isfinite(p.m_wet) && p.m_wet >= p.m_dry))
    fail("m_wet", num(p.m_wet), "must be finite and >= m_dry = " + num(p.m_dry));
  if (!(std::isfinite(p.T_min) && p.T_min >= 0.0)) fail("T_min", num(p.T_min), "must be >= 0");
  if (!(std::isfinite(p.T_max) && p.T_max > p.T_min))
    fail("T_max", num(p.T_max), "must be finite and > T_min = " + num(p.T_min));
  constexpr double half_pi = std::numbers::pi / 2.0;
  if (!(p.gimbal_max > 0.0 && p.gimbal_max < half_pi))
    fail("gimbal_max", num(p.gimbal_max), "must lie in (0, pi/2) rad");
  if (!(std::isfinite(p.omega_max) && p.omega_max > 0.0))
    fail("omega_max", num(p.omega_max), "must be > 0 rad per time unit");
  if (!(p.glide_slope > 0.0 && p.glide_slope <= half_pi))
    fail("glide_slope", num(p.glide_slope), "must lie in (0, pi/2] rad (pi/2: no constraint)");
  if (!(std::isfinite(p.glide_slope_ground_radius) && p.glide_slope_ground_radius >= 0.0))
    fail("glide_slope_ground_radius", num(p.glide_slope_ground_radius),
         "must be finite and >= 0 (0: the cone's apex at the pad)");
  if (!(std::isfinite(p.roll_torque_max) && p.roll_torque_max >= 0.0))
    fail("roll_torque_max", num(p.roll_torque_max), "must be finite and >= 0 (0: no roll control)");
}

}  // namespace hoclbf::models
