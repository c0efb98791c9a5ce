// hoclbf::scvx::Discretization — exact first-order-hold discretisation of the 6-DoF rocket
// about a reference trajectory (docs/method.md §10, docs/scvx.md §2).
//
// Time is normalised to τ ∈ [0, 1] with the dilation σ (t = σ τ), so dx/dτ = σ f(x, u).
// The input is first-order hold on K nodes: on [τ_k, τ_{k+1}]
//   u(τ) = λ⁻(τ) u_k + λ⁺(τ) u_{k+1},   λ⁻ = (τ_{k+1} − τ)/Δτ,   λ⁺ = (τ − τ_k)/Δτ.
// For each interval the reference state x̄(τ) is integrated from x̄_k together with the
// sensitivities of the flow map (state-transition matrix and input/dilation matrices):
//   Φ' = A Φ,  Φ(τ_k) = I          A = σ̄ ∂f/∂x,  B = σ̄ ∂f/∂u (at x̄(τ), ū(τ))
//   B⁻' = A B⁻ + B λ⁻,  B⁺' = A B⁺ + B λ⁺,  Σ' = A Σ + f,   all zero at τ_k,
// which gives the affine model
//   x_{k+1} = A_k x_k + B⁻_k u_k + B⁺_k u_{k+1} + Σ_k σ + z_k,
//   z_k = x̄(τ_{k+1}) − A_k x̄_k − B⁻_k ū_k − B⁺_k ū_{k+1} − Σ_k σ̄   (A_k = Φ(τ_{k+1})).
// Jacobians come from forward-mode AD (math/autodiff.hpp) of models::Rocket6DoF::dynamics:
// no finite differences, no second copy of the equations of motion.
//
// Usage:
//   hoclbf::models::Rocket6DoF rocket;
//   hoclbf::scvx::Discretization disc(rocket, /*K=*/50, /*rk4_substeps=*/6,
//                                     hoclbf::scvx::VelocityFrame::Inertial);
//   double defect = disc.compute(X, U, sigma);     // X 14×K, U 4×K; allocation-free
//   const auto& A0 = disc.A(0);                      // 14×14, also Bm(k), Bp(k), S(k), z(k)
//   auto x1 = disc.propagate(X.col(0), U.col(0), U.col(1), sigma);   // nonlinear, one interval
#pragma once

#include <Eigen/Core>
#include <vector>

#include "hoclbf/math/integrators.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::scvx {

inline constexpr int kNx = models::Rocket6DoF::kStateDim;  ///< 14
inline constexpr int kNu = models::Rocket6DoF::kInputDim;  ///< 4: u = (T_B, τ_roll)

using StateVector = Eigen::Matrix<double, kNx, 1>;
using InputVector = Eigen::Matrix<double, kNu, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNx, kNu>;

/// Coordinates the convexification works in (docs/scvx.md §2).
enum class VelocityFrame {
  /// x̃ = (m, r_I, v_I, q, ω_B), v_I = C_IB(q) v_B: the coordinates of Szmuk & Açıkmeşe and
  /// SCpp. ṙ = v_I is linear, which keeps the linearisation good over large attitude steps.
  Inertial,
  /// x = (m, r_I, v_B, q, ω_B), the model's own state (ṙ = C_IB v_B is bilinear).
  Body,
};

/// The model state (body-frame velocity) in the given coordinates, and back. With the
/// homogeneous DCM of math::dcm the pair is an exact inverse for any non-zero q.
StateVector to_frame(VelocityFrame frame, const StateVector& x_body);
StateVector from_frame(VelocityFrame frame, const StateVector& x_frame);

/// dx/dt in the given coordinates: for Inertial, Rocket6DoF::dynamics composed with the
/// change of variables (v̇_I = C_IB v̇_B + (dC_IB/dt) v_B by the chain rule, the second term as
/// a dual tangent along q̇) — the equations of motion are not written a second time.
StateVector frame_dynamics(const models::Rocket6DoF& model, VelocityFrame frame,
                           const StateVector& x, const InputVector& u) noexcept;

/// f(x, u), ∂f/∂x and ∂f/∂u at one point in the given coordinates, by forward-mode AD (one
/// dual evaluation per state and input direction).
void rocket_jacobians(const models::Rocket6DoF& model, VelocityFrame frame, const StateVector& x,
                      const InputVector& u, StateVector& f, StateMatrix& f_x,
                      InputMatrix& f_u) noexcept;

class Discretization {
 public:
  /// K ≥ 2 nodes on τ ∈ [0, 1]; rk4_substeps ≥ 1 fixed RK4 steps per interval; states X in
  /// the coordinates `frame`. Allocates.
  Discretization(const models::Rocket6DoF& model, int K, int rk4_substeps,
                 VelocityFrame frame = VelocityFrame::Body);

  int nodes() const noexcept { return K_; }
  int substeps() const noexcept { return substeps_; }

  /// Discretises about the reference (X 14×K, U 4×K, sigma). Returns the largest nodal
  /// defect max_k ‖x̄(τ_{k+1}) − X_{k+1}‖∞ of the reference (0 for a dynamically consistent
  /// one), or +∞ when the integration produced a non-finite value. Allocation-free.
  double compute(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, double sigma) noexcept;

  const StateMatrix& A(int k) const { return A_[static_cast<std::size_t>(k)]; }
  const InputMatrix& Bm(int k) const { return Bm_[static_cast<std::size_t>(k)]; }
  const InputMatrix& Bp(int k) const { return Bp_[static_cast<std::size_t>(k)]; }
  const StateVector& S(int k) const { return S_[static_cast<std::size_t>(k)]; }
  const StateVector& z(int k) const { return z_[static_cast<std::size_t>(k)]; }
  /// x̄(τ_{k+1}): the reference propagated over interval k from X_k (last compute()).
  const StateVector& propagated(int k) const { return x_end_[static_cast<std::size_t>(k)]; }

  /// The nonlinear flow over one interval with the FOH input (same RK4 grid as compute()).
  StateVector propagate(const StateVector& x_k, const InputVector& u_k, const InputVector& u_kp1,
                        double sigma) noexcept;
  /// max_k ‖propagate(X_k, U_k, U_{k+1}, σ) − X_{k+1}‖∞ without the sensitivities (cheap);
  /// +∞ on a non-finite value. Allocation-free.
  double defect(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, double sigma) noexcept;

 private:
  // Augmented vector [x (14) | Φ (14×14) | B⁻ (14×4) | B⁺ (14×4) | Σ (14)], column-major.
  static constexpr int kSens = kNx + 2 * kNu + 1;  // 23 columns of sensitivities
  static constexpr int kAug = kNx + kNx * kSens;   // 336
  using Augmented = Eigen::Matrix<double, kAug, 1>;

  models::Rocket6DoF model_;
  VelocityFrame frame_;
  int K_;
  int substeps_;
  math::Rk4<Augmented> rk4_aug_;
  math::Rk4<StateVector> rk4_x_;
  std::vector<StateMatrix> A_;
  std::vector<InputMatrix> Bm_, Bp_;
  std::vector<StateVector> S_, z_, x_end_;
  Augmented v_;
};

}  // namespace hoclbf::scvx
