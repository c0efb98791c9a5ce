// A self-contained closed loop for the rocket tests and benchmark: zero-order hold, fixed
// RK4 sub-steps, every safety function checked at every control step AND every RK4
// sub-step, every input limit checked at every control step (the input is constant over the
// period), ground contact (r_z ≤ 0) located by linear interpolation inside the sub-step.
// It is independent of the sim layer on purpose: the tests cross-check the scenarios
// against it, and it lets the controller be tuned before the simulator is wired.
//
//   RocketController ctrl(settings, x0);
//   LandingRun run = simulate_landing(ctrl, x0, {.dt = 0.02, .t_max = 30.0});
//   EXPECT_TRUE(run.landed(thresholds));
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/models/rocket_hoclbf.hpp"

namespace hoclbf::rocket_test {

using models::Rocket6DoF;
using models::RocketController;

struct LandingSimSettings {
  double dt = 0.02;
  double t_max = 30.0;
  int rk4_substeps = 4;
  bool log = false;  ///< keep the trajectory (step states and inputs)
  /// Stop rule of Algorithm 1 (method.md §6) on position: ‖r − r_f‖ < stop_epsilon ends the
  /// run as a touchdown (the glide-slope apex can only be reached asymptotically).
  double stop_epsilon = 0.05;
};

/// Landing thresholds (docs/rocket.md §5).
struct LandingThresholds {
  double pad_radius = 0.5;
  double speed_max = 0.3;
  double tilt_max = 5.0 * 3.14159265358979323846 / 180.0;
  double rate_max = 0.1;
};

struct LandingRun {
  bool contact = false;    ///< ended by ground contact or by the stop rule
  bool stop_rule = false;  ///< ended by the stop rule
  double t_final = 0.0;
  Eigen::Matrix<double, 14, 1> x_final;
  long steps = 0, substeps = 0;
  long not_solved = 0;  ///< steps whose status was not Solved/ReducedAccuracy
  long infeasible = 0;
  double first_failure_time = -1.0;
  // Smallest safety values over steps and sub-steps (the glide slope only once active).
  double min_dry_mass = 1e300, min_rate = 1e300, min_glide = 1e300;
  bool glide_ever_active = false;
  // Largest input-limit violation (≤ 0 is satisfied): ‖T‖ − T_max, cos δ‖T‖ − T_z, T_min − T_z.
  double max_thrust_violation = -1e300, max_gimbal_violation = -1e300, max_tmin_violation = -1e300;
  std::vector<double> step_us;
  std::vector<double> time;
  std::vector<Eigen::Matrix<double, 14, 1>> states;
  std::vector<Eigen::Vector3d> inputs;
  std::vector<int> status;

  double landing_error() const { return x_final.segment<2>(Rocket6DoF::kPosition).norm(); }
  double touchdown_speed() const { return x_final.segment<3>(Rocket6DoF::kVelocity).norm(); }
  double tilt() const {
    return math::tilt_angle(Eigen::Vector4d(x_final.segment<4>(Rocket6DoF::kAttitude)));
  }
  double rate() const { return x_final.segment<3>(Rocket6DoF::kRate).norm(); }
  bool landed(const LandingThresholds& th) const {
    return contact && landing_error() <= th.pad_radius && touchdown_speed() <= th.speed_max &&
           tilt() <= th.tilt_max && rate() <= th.rate_max;
  }
};

inline LandingRun simulate_landing(RocketController& ctrl, const Eigen::VectorXd& x0,
                                   const LandingSimSettings& s) {
  const Rocket6DoF& model = ctrl.model();
  const models::Rocket6DoFParameters& P = model.parameters();
  LandingRun run;
  ctrl.reset(x0);
  Eigen::Matrix<double, 14, 1> x = x0;
  Eigen::VectorXd xd(14);
  const double h = s.dt / s.rk4_substeps;
  auto check_safety = [&](const Eigen::Matrix<double, 14, 1>& y) {
    run.min_dry_mass = std::min(run.min_dry_mass, y(Rocket6DoF::kMass) - P.m_dry);
    run.min_rate = std::min(
        run.min_rate, P.omega_max * P.omega_max - y.segment<3>(Rocket6DoF::kRate).squaredNorm());
    if (ctrl.glide_slope_active()) {
      run.glide_ever_active = true;
      run.min_glide = std::min(
          run.min_glide, models::glide_slope_h(y.segment<3>(Rocket6DoF::kPosition), P.glide_slope));
    }
  };
  double t = 0.0;
  const long max_steps = static_cast<long>(std::ceil(s.t_max / s.dt - 1e-9));
  for (long k = 0; k < max_steps; ++k) {
    t = k * s.dt;
    if ((x.segment<3>(Rocket6DoF::kPosition) - ctrl.settings().guidance.r_f).norm() <
        s.stop_epsilon) {
      run.contact = run.stop_rule = true;
      run.t_final = t;
      run.x_final = x;
      return run;
    }
    xd = x;
    const auto t0 = std::chrono::steady_clock::now();
    const control::StepResult& r = ctrl.step(t, xd);
    const auto t1 = std::chrono::steady_clock::now();
    run.step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    check_safety(x);  // after step(): the glide-slope latch reflects this state
    ++run.steps;
    if (!control::is_solved(r.status)) {
      ++run.not_solved;
      if (r.status == control::StepStatus::Infeasible) ++run.infeasible;
      if (run.first_failure_time < 0.0) run.first_failure_time = t;
    }
    const Eigen::Vector3d u = r.u;  // on failure: the last solved input (hold)
    const double Tn = u.norm();
    run.max_thrust_violation = std::max(run.max_thrust_violation, Tn - P.T_max);
    run.max_gimbal_violation =
        std::max(run.max_gimbal_violation, std::cos(P.gimbal_max) * Tn - u(2));
    run.max_tmin_violation = std::max(run.max_tmin_violation, P.T_min - u(2));
    if (s.log) {
      run.time.push_back(t);
      run.states.push_back(x);
      run.inputs.push_back(u);
      run.status.push_back(static_cast<int>(r.status));
    }
    // Zero-order hold, RK4 sub-steps.
    auto f = [&](const Eigen::Matrix<double, 14, 1>& y) {
      Eigen::Matrix<double, 14, 1> d;
      model.dynamics(y, u, d);
      return d;
    };
    for (int i = 0; i < s.rk4_substeps; ++i) {
      const Eigen::Matrix<double, 14, 1> k1 = f(x);
      const Eigen::Matrix<double, 14, 1> k2 = f(x + 0.5 * h * k1);
      const Eigen::Matrix<double, 14, 1> k3 = f(x + 0.5 * h * k2);
      const Eigen::Matrix<double, 14, 1> k4 = f(x + h * k3);
      Eigen::Matrix<double, 14, 1> xn = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      ++run.substeps;
      const double z0 = x(Rocket6DoF::kPosition + 2), z1 = xn(Rocket6DoF::kPosition + 2);
      if (z1 <= 0.0) {
        const double a = z0 / (z0 - z1);
        Eigen::Matrix<double, 14, 1> xc = x + a * (xn - x);
        xc(Rocket6DoF::kPosition + 2) = 0.0;
        run.contact = true;
        run.t_final = t + (i + a) * h;
        run.x_final = xc;
        // Contact state: the glide slope is checked up to (not at) the apex plane; see
        // docs/rocket.md §5 (h(z = 0) = −cot²γ‖r_xy‖² < 0 for any lateral miss).
        return run;
      }
      x = xn;
      check_safety(x);
    }
    Rocket6DoF::normalise_attitude(x);
  }
  run.t_final = max_steps * s.dt;
  run.x_final = x;
  return run;
}

}  // namespace hoclbf::rocket_test
