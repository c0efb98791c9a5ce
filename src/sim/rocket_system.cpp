// The rocket HOCLBF controller as a closed-loop system (docs/rocket.md §1, §5).
#include "hoclbf/sim/rocket_system.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/sim/controller_system.hpp"

namespace hoclbf::sim {

namespace {

using R = models::Rocket6DoF;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

void check_positive(double v, const char* field) {
  if (!(std::isfinite(v) && v > 0.0))
    throw std::invalid_argument(std::string("rocket landing rule: ") + field + " = " + num(v) +
                                " must be > 0");
}

}  // namespace

RocketSystem::RocketSystem(models::RocketController controller, RocketLandingRule rule)
    : controller_(std::move(controller)), rule_(rule) {
  check_positive(rule_.stop_epsilon, "stop_epsilon");
  check_positive(rule_.pad_radius, "pad_radius");
  check_positive(rule_.speed_max, "speed_max");
  check_positive(rule_.tilt_max, "tilt_max");
  check_positive(rule_.rate_max, "rate_max");
  SignalLayout& L = layout_;
  L.state = {"m",   "r.x", "r.y", "r.z", "v.x",     "v.y",     "v.z",
             "q.w", "q.x", "q.y", "q.z", "omega.x", "omega.y", "omega.z"};
  L.state_groups = {{"m", R::kMass, 1},
                    {"r", R::kPosition, 3},
                    {"v", R::kVelocity, 3},
                    {"q", R::kAttitude, 4},
                    {"omega", R::kRate, 3}};
  L.input = {"T.x", "T.y", "T.z"};
  for (const auto& c : controller_.without_glide_slope().clfs()) {
    L.clf.push_back(c.name);
    L.delta.push_back(c.name);
    L.rate.push_back(c.name);
  }
  // The controller with the glide slope has every CBF of the one without, plus the glide
  // slope last (RocketController::kCbf*): its names cover both programs.
  const control::Controller& full = controller_.with_glide_slope() != nullptr
                                        ? *controller_.with_glide_slope()
                                        : controller_.without_glide_slope();
  for (const auto& c : full.cbfs()) {
    L.cbf.push_back(c.name);
    if (c.relative_degree == 1) {
      L.class_k.push_back(c.name);
    } else {
      for (int k = 1; k <= c.relative_degree; ++k)
        L.class_k.push_back(c.name + "_" + std::to_string(k));
    }
  }
  L.events = {"arrival", "ground"};
}

void RocketSystem::dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                            Eigen::VectorXd& xdot) noexcept {
  controller_.model().dynamics(x, u, xdot);
}

void RocketSystem::control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                           StepReport& report) noexcept {
  if (pending_reset_) {
    // The latch "inside the cone from the start" is decided on the run's initial state.
    controller_.reset(x);
    pending_reset_ = false;
  }
  const control::StepResult& r = controller_.step(t, x);
  report.status = from_control(r.status);
  report.message = r.message;
  report.solver_iterations = r.iterations;
  u = r.u;
  report.clf = r.clf_value;
  report.delta = r.delta;
  report.rate = r.c;
  // Before the glide-slope HOCBF is in the program its coefficients do not exist: NaN.
  report.class_k.setConstant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Index np = std::min(r.p.size(), report.class_k.size());
  report.class_k.head(np) = r.p.head(np);
}

void RocketSystem::safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept {
  const models::Rocket6DoFParameters& P = controller_.settings().vehicle;
  h(models::RocketController::kCbfDryMass) = x(R::kMass) - P.m_dry;
  h(models::RocketController::kCbfRate) =
      P.omega_max * P.omega_max - x.segment<3>(R::kRate).squaredNorm();
  if (h.size() > models::RocketController::kCbfGlideSlope) {
    // The glide slope is a constraint only once the vehicle has been inside the cone
    // (docs/rocket.md §1): before that its value is not a safety margin (+inf).
    const Eigen::Vector3d r = x.segment<3>(R::kPosition);
    const double hg = models::glide_slope_h(r, P.glide_slope);
    const bool inside = r(2) > 0.0 && hg >= 0.0;
    h(models::RocketController::kCbfGlideSlope) =
        controller_.glide_slope_active() || inside ? hg : std::numeric_limits<double>::infinity();
  }
}

void RocketSystem::events(double, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept {
  const Eigen::Vector3d r = x.segment<3>(R::kPosition);
  g(kEventArrival) = (r - controller_.settings().guidance.r_f).norm() - rule_.stop_epsilon;
  g(kEventGround) = r(2);
}

void RocketSystem::project_state(Eigen::VectorXd& x) noexcept {
  R::normalise_attitude(x);
}

void RocketSystem::reset() {
  pending_reset_ = true;
  // Until the first control step the latch is off (safety() then reports the cone's value
  // only where the vehicle is inside it).
  Eigen::VectorXd outside = Eigen::VectorXd::Zero(R::kStateDim);
  controller_.reset(outside);
}

EventVerdict RocketSystem::classify_event(int index, double, const Eigen::VectorXd& x) const {
  const Eigen::Vector3d e = x.segment<3>(R::kPosition) - controller_.settings().guidance.r_f;
  const double lateral = e.head<2>().norm();
  const double speed = x.segment<3>(R::kVelocity).norm();
  const double tilt = math::tilt_angle(Eigen::Vector4d(x.segment<4>(R::kAttitude)));
  const double rate = x.segment<3>(R::kRate).norm();
  const bool ok = lateral <= rule_.pad_radius && speed <= rule_.speed_max &&
                  tilt <= rule_.tilt_max && rate <= rule_.rate_max;
  std::string how = index == kEventArrival
                        ? "arrival within stop_epsilon = " + num(rule_.stop_epsilon)
                        : std::string("ground contact");
  std::string detail = "lateral error " + num(lateral) + " (<= " + num(rule_.pad_radius) +
                       "), speed " + num(speed) + " (<= " + num(rule_.speed_max) + "), tilt " +
                       num(tilt * 180.0 / 3.14159265358979323846) +
                       " deg (<= " + num(rule_.tilt_max * 180.0 / 3.14159265358979323846) +
                       "), |omega| " + num(rate) + " (<= " + num(rule_.rate_max) + ")";
  if (ok) return {Outcome::Landed, "landed: " + how + "; " + detail};
  return {Outcome::Failed, "crashed: " + how + " outside the landing thresholds; " + detail};
}

}  // namespace hoclbf::sim
