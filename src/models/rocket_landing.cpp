// The rocket's landing rule (docs/rocket.md §5).
#include "hoclbf/models/rocket_landing.hpp"

#include <cmath>
#include <stdexcept>

#include "hoclbf/math/format.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::models {

namespace {

std::string num(double v) {
  return math::format_number(v);
}

void check_positive(double v, const char* field) {
  if (!(std::isfinite(v) && v > 0.0))
    throw std::invalid_argument(std::string("rocket landing rule: ") + field + " = " + num(v) +
                                " must be > 0");
}

}  // namespace

void validate(const RocketLandingRule& rule) {
  check_positive(rule.stop_epsilon, "stop_epsilon");
  check_positive(rule.pad_radius, "pad_radius");
  check_positive(rule.speed_max, "speed_max");
  check_positive(rule.tilt_max, "tilt_max");
  check_positive(rule.rate_max, "rate_max");
}

bool RocketTouchdown::within(const RocketLandingRule& rule) const noexcept {
  return lateral <= rule.pad_radius && speed <= rule.speed_max && tilt <= rule.tilt_max &&
         rate <= rule.rate_max;
}

std::string RocketTouchdown::describe(const RocketLandingRule& rule) const {
  constexpr double deg = 180.0 / std::numbers::pi;
  return "lateral error " + num(lateral) + " (<= " + num(rule.pad_radius) + "), speed " +
         num(speed) + " (<= " + num(rule.speed_max) + "), tilt " + num(tilt * deg) +
         " deg (<= " + num(rule.tilt_max * deg) + "), |omega| " + num(rate) +
         " (<= " + num(rule.rate_max) + ")";
}

RocketTouchdown rocket_touchdown(const Eigen::VectorXd& x, const Eigen::Vector3d& r_f) {
  using R = Rocket6DoF;
  RocketTouchdown t;
  t.lateral = (x.segment<3>(R::kPosition) - r_f).head<2>().norm();
  t.speed = x.segment<3>(R::kVelocity).norm();
  t.tilt = math::tilt_angle(Eigen::Vector4d(x.segment<4>(R::kAttitude)));
  t.rate = x.segment<3>(R::kRate).norm();
  return t;
}

void rocket_landing_events(const RocketLandingRule& rule, const Eigen::Vector3d& r_f,
                           const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept {
  const Eigen::Vector3d r = x.segment<3>(Rocket6DoF::kPosition);
  g(kRocketEventArrival) = (r - r_f).norm() - rule.stop_epsilon;
  g(kRocketEventGround) = r(2);
}

}  // namespace hoclbf::models
