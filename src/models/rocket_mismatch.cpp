// The true rocket of a model-mismatch run (include/hoclbf/models/rocket_mismatch.hpp).
#include "hoclbf/models/rocket_mismatch.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

#include "hoclbf/math/format.hpp"

namespace hoclbf::models {

namespace {
[[noreturn]] void bad(const std::string& field, double v, const std::string& why) {
  throw std::invalid_argument("RocketMismatch." + field + " = " + math::format_number(v) + ": " +
                              why);
}

Eigen::Matrix3d rotation(const Eigen::Vector3d& theta) {
  const double angle = theta.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, theta / angle).toRotationMatrix();
}
}  // namespace

Rocket6DoFParameters true_vehicle(const Rocket6DoFParameters& model, const RocketMismatch& mis) {
  Rocket6DoFParameters p = model;
  if (mis.m_dry) p.m_dry = *mis.m_dry;
  if (p.m_wet < p.m_dry) p.m_wet = p.m_dry;  // m_wet plays no part in the true dynamics
  if (mis.alpha) p.alpha = *mis.alpha;
  if (mis.J_diag) p.J = mis.J_diag->asDiagonal();
  if (!(mis.J_scale > 0.0) || !std::isfinite(mis.J_scale))
    bad("J_scale", mis.J_scale, "must be > 0");
  p.J *= mis.J_scale;
  p.r_T += mis.r_T_offset;
  if (!(mis.thrust_scale > 0.0) || !std::isfinite(mis.thrust_scale))
    bad("thrust_scale", mis.thrust_scale, "must be > 0");
  if (!std::isfinite(mis.mass_offset) || !(p.m_dry + mis.mass_offset > 0.0))
    bad("mass_offset", mis.mass_offset,
        "must be finite and > -m_dry = " + math::format_number(-p.m_dry));
  if (!mis.misalignment.allFinite() || !mis.gimbal_bias.allFinite())
    throw std::invalid_argument("RocketMismatch: misalignment and gimbal_bias must be finite");
  validate(p);
  return p;
}

Eigen::Matrix3d thrust_transform(const RocketMismatch& mis) {
  const Eigen::Vector3d gimbal(mis.gimbal_bias(0), mis.gimbal_bias(1), 0.0);
  return mis.thrust_scale * rotation(mis.misalignment) * rotation(gimbal);
}

MismatchedRocket::MismatchedRocket(const Rocket6DoFParameters& model,
                                   const RocketMismatch& mismatch)
    : truth_(true_vehicle(model, mismatch)), mis_(mismatch), A_(thrust_transform(mismatch)) {
  transform_ = !A_.isIdentity(0.0);
}

void MismatchedRocket::physical_state(const Eigen::VectorXd& x, State& xp) const {
  xp = x;
  xp(Rocket6DoF::kMass) += mis_.mass_offset;
}

void MismatchedRocket::dynamics(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                Eigen::VectorXd& xdot) const {
  Input u_true = u.head<Rocket6DoF::kInputDim>();
  if (x(Rocket6DoF::kMass) <= truth_.parameters().m_dry) {
    u_true.head<3>().setZero();  // tanks empty: no thrust, no mass flow
  } else if (transform_) {
    const Eigen::Vector3d T = u.head<3>();
    u_true.head<3>() = A_ * T;
  }
  if (mis_.mass_offset != 0.0) {
    State xp;
    physical_state(x, xp);
    truth_.dynamics(xp, u_true, xdot);
  } else {
    truth_.dynamics(x, u_true, xdot);
  }
}

void MismatchedRocket::add_disturbance(const Eigen::VectorXd& x, const Eigen::VectorXd& d,
                                       Eigen::VectorXd& xdot) const {
  if (mis_.mass_offset != 0.0) {
    State xp;
    physical_state(x, xp);
    truth_.add_disturbance(xp, d, xdot);
  } else {
    truth_.add_disturbance(x, d, xdot);
  }
}

}  // namespace hoclbf::models
