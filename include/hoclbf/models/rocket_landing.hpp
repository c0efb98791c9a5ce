// hoclbf::models — when a rocket run counts as a landing (docs/rocket.md §5): the run ends at
// "arrival" (‖r − r_f‖ < stop_epsilon, the stop rule of Algorithm 1 on position) or at
// "ground" contact (r_z = 0); it is a landing when the touchdown state is within every
// threshold.
//
// Usage:
//   hoclbf::models::RocketLandingRule rule;                   // defaults: docs/rocket.md §5
//   validate(rule);
//   auto td = hoclbf::models::rocket_touchdown(x, r_f);
//   bool landed = td.within(rule);
#pragma once

#include <Eigen/Core>
#include <numbers>
#include <string>

namespace hoclbf::models {

struct RocketLandingRule {
  double stop_epsilon = 0.1;  ///< "arrival": ‖r − r_f‖ < ε
  double pad_radius = 0.5;    ///< lateral error ‖(r − r_f)_xy‖ ≤ this
  double speed_max = 0.3;     ///< ‖v‖ ≤ this
  double tilt_max = 5.0 * std::numbers::pi / 180.0;  ///< tilt ≤ this [rad]
  double rate_max = 0.1;                             ///< ‖ω‖ ≤ this [rad per time unit]
};

/// The glide-slope cone's default radius at the pad's plane as a fraction of pad_radius
/// (Rocket6DoFParameters::glide_slope_ground_radius, docs/rocket.md §1): the cone meets the
/// ground inside the pad with 0.6 pad radii to spare, and its radius there (0.2 for the
/// default pad) is twice the largest touchdown lateral error of the nominal landings, so it
/// does not bind in the last metre.
inline constexpr double kGlideSlopeGroundRadiusFraction = 0.4;

/// Every field finite and > 0; throws std::invalid_argument naming the field and value.
void validate(const RocketLandingRule& rule);

/// The touchdown figures of a state x = (m, r_I, v_B, q, ω_B) against the pad r_f.
struct RocketTouchdown {
  double lateral = 0.0;  ///< ‖(r − r_f)_xy‖
  double speed = 0.0;    ///< ‖v‖
  double tilt = 0.0;     ///< angle of body z from vertical [rad]
  double rate = 0.0;     ///< ‖ω‖
  bool within(const RocketLandingRule& rule) const noexcept;
  /// "lateral error … (<= …), speed …, tilt … deg, |omega| …" for messages.
  std::string describe(const RocketLandingRule& rule) const;
};
RocketTouchdown rocket_touchdown(const Eigen::VectorXd& x, const Eigen::Vector3d& r_f);

/// The event functions: g = (‖r − r_f‖ − ε, r_z); allocation-free.
inline constexpr int kRocketEventArrival = 0, kRocketEventGround = 1;
void rocket_landing_events(const RocketLandingRule& rule, const Eigen::Vector3d& r_f,
                           const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept;

}  // namespace hoclbf::models
