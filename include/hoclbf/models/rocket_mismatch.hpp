// hoclbf::models — the TRUE rocket of a model-mismatch run: a Rocket6DoF with the vehicle's
// real parameters plus an input transform between the commanded and the delivered thrust
// (docs/scenarios.md §[plant]). The controller keeps its own model (the [model] table); the
// closed loop's plant is sim::ModelPlant<MismatchedRocket>.
//
// What the true vehicle does differently, each relative to the controller's model:
//   T_delivered = thrust_scale · R(misalignment) · R(gimbal_bias) · T_commanded   (body frame)
//     R(θ): the rotation by the rotation vector θ (rad); gimbal_bias = (about body x,
//     about body y). Only the thrust T = u.head<3>() is transformed; further input
//     entries pass through unchanged.
//   engine flame-out: once m ≤ m_dry (the TRUE dry mass: the vehicle's tanks are empty),
//     the engine delivers no thrust (and burns nothing);
//   mass_offset: unmodelled mass the vehicle carries beyond its state m (the translational
//     acceleration is (T + C_BI F)/(m + mass_offset));
//   alpha, J, r_T: the true mass flow per unit thrust, inertia and thrust point.
//
// Usage:
//   models::RocketMismatch mis;  mis.thrust_scale = 0.95;  mis.r_T_offset = {0.001, 0, 0};
//   sim::ModelPlant<models::MismatchedRocket> plant(
//       models::MismatchedRocket(controller_vehicle, mis), io::rocket_plant_layout(),
//       models::Rocket6DoF::kStateDim, models::Rocket6DoF::kInputDim);
#pragma once

#include <Eigen/Core>
#include <optional>

#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::models {

/// The true vehicle relative to the controller's model; every default = "as the model".
struct RocketMismatch {
  std::optional<double> m_dry;            ///< true dry mass (flame-out); model's
  double mass_offset = 0.0;               ///< unmodelled mass; m_dry + offset > 0
  std::optional<double> alpha;            ///< true mass flow per unit thrust, ≥ 0
  std::optional<Eigen::Vector3d> J_diag;  ///< true principal inertia (else model J)
  double J_scale = 1.0;                   ///< J_true = J_scale · (J_diag or model J)
  Eigen::Vector3d r_T_offset = Eigen::Vector3d::Zero();    ///< added to the model's r_T
  double thrust_scale = 1.0;                               ///< > 0
  Eigen::Vector3d misalignment = Eigen::Vector3d::Zero();  ///< rotation vector [rad], body
  Eigen::Vector2d gimbal_bias = Eigen::Vector2d::Zero();   ///< about body x, y [rad]
};

/// The true vehicle's parameters: the model's with the mismatch's m_dry, alpha, J, r_T.
/// Throws std::invalid_argument naming the field (models::validate, plus the mismatch's own
/// ranges).
Rocket6DoFParameters true_vehicle(const Rocket6DoFParameters& model, const RocketMismatch& mis);

/// thrust_scale · R(misalignment) · R(gimbal_bias): commanded → delivered body thrust.
Eigen::Matrix3d thrust_transform(const RocketMismatch& mis);

/// A model struct for sim::ModelPlant: dynamics, add_disturbance, project_state.
class MismatchedRocket {
 public:
  MismatchedRocket(const Rocket6DoFParameters& model, const RocketMismatch& mismatch);

  /// ẋ of the true vehicle (see the file comment). Allocation-free.
  void dynamics(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const;
  /// d = (F_I, τ_B) as Rocket6DoF::add_disturbance, on the vehicle's physical mass.
  void add_disturbance(const Eigen::VectorXd& x, const Eigen::VectorXd& d,
                       Eigen::VectorXd& xdot) const;
  void project_state(Eigen::VectorXd& x) const { Rocket6DoF::normalise_attitude(x); }

  const Rocket6DoF& vehicle() const noexcept { return truth_; }
  const RocketMismatch& mismatch() const noexcept { return mis_; }
  const Eigen::Matrix3d& transform() const noexcept { return A_; }

 private:
  using State = Rocket6DoF::State<double>;
  using Input = Eigen::Matrix<double, Rocket6DoF::kInputDim, 1>;
  void physical_state(const Eigen::VectorXd& x, State& xp) const;

  Rocket6DoF truth_;
  RocketMismatch mis_;
  Eigen::Matrix3d A_ = Eigen::Matrix3d::Identity();
  bool transform_ = false;  // A ≠ I
};

}  // namespace hoclbf::models
