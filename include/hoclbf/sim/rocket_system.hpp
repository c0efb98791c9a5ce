// hoclbf::sim::RocketSystem — the 6-DoF powered-descent rocket and its HOCLBF (or base
// CLF-CBF) controller (models::RocketController, docs/rocket.md) as a ControlledSystem for the
// closed loop of docs/method.md §6.
//
// Why not ControllerSystem: the rocket's guidance law sets the velocity, attitude and rate
// targets and the thrust reference before EVERY step, and switches between two programs
// (without / with the glide-slope HOCBF) once the vehicle is inside the cone
// (docs/rocket.md §1, §3); RocketController::step() does both.
//
// Signals: state m, r.{x,y,z}, v.{x,y,z}, q.{w,x,y,z}, omega.{x,y,z} (groups m, r, v, q,
// omega); input T.{x,y,z} (body frame); CLFs position, velocity, attitude, rate; safety
// functions dry_mass, rate_limit, glide_slope (the last only for γ < 90°; +inf while the
// vehicle is outside the cone and the HOCBF is not yet in the program); class-K columns
// dry_mass, rate_limit, glide_slope_1, glide_slope_2 (NaN before the glide slope is active).
// Events: "arrival" ‖r − r_f‖ − ε (the stop rule of Algorithm 1 on position, located inside
// the sub-step) and "ground" r_z (contact). Either ends the run; classify_event() says
// Landed when the landing thresholds of docs/rocket.md §5 hold, else Failed.
//
// Usage:
//   models::RocketController ctrl(settings, x0);
//   sim::RocketSystem plant(std::move(ctrl), {.stop_epsilon = 0.1});
//   sim::ClosedLoop loop;  loop.setup(plant, loop_settings, x0);  loop.run();
#pragma once

#include <Eigen/Core>

#include "hoclbf/models/rocket_hoclbf.hpp"
#include "hoclbf/sim/system.hpp"

namespace hoclbf::sim {

/// When a run that ends by an event counts as a landing (docs/rocket.md §5).
struct RocketLandingRule {
  double stop_epsilon = 0.1;       ///< "arrival" event: ‖r − r_f‖ < ε
  double pad_radius = 0.5;         ///< lateral error ‖(r − r_f)_xy‖ ≤ this
  double speed_max = 0.3;          ///< ‖v‖ ≤ this
  double tilt_max = 0.0872664626;  ///< tilt ≤ this [rad] (5°)
  double rate_max = 0.1;           ///< ‖ω‖ ≤ this [rad per time unit]
};

class RocketSystem final : public ControlledSystem {
 public:
  /// Throws std::invalid_argument naming a non-positive / non-finite landing-rule field.
  RocketSystem(models::RocketController controller, RocketLandingRule rule);

  static constexpr int kEventArrival = 0, kEventGround = 1;

  const SignalLayout& layout() const noexcept override { return layout_; }
  void dynamics(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                Eigen::VectorXd& xdot) noexcept override;
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport& report) noexcept override;
  void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override;
  void events(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) noexcept override;
  void project_state(Eigen::VectorXd& x) noexcept override;
  /// The glide-slope latch is re-decided from the state of the first control step.
  void reset() override;
  EventVerdict classify_event(int index, double t, const Eigen::VectorXd& x) const override;

  /// The program of whichever controller (with or without the glide-slope HOCBF) ran last.
  const conic::Problem* latest_program() const noexcept override {
    return &active_controller().problem();
  }
  const conic::Settings* latest_program_settings() const noexcept override {
    return &active_controller().settings().solver;
  }

  std::string_view latest_message() const noexcept override {
    return active_controller().result().message;
  }

  models::RocketController& controller() noexcept { return controller_; }
  const models::RocketController& controller() const noexcept { return controller_; }
  const RocketLandingRule& landing_rule() const noexcept { return rule_; }

 private:
  const control::Controller& active_controller() const noexcept {
    return controller_.glide_slope_active() && controller_.with_glide_slope() != nullptr
               ? *controller_.with_glide_slope()
               : controller_.without_glide_slope();
  }

  models::RocketController controller_;
  RocketLandingRule rule_;
  SignalLayout layout_;
  bool pending_reset_ = true;
};

}  // namespace hoclbf::sim
