// The built-in SCvx cases, the validation of problems and settings, and the names of the
// enums (docs/scvx.md §1, §3, §8).
#include <cmath>
#include <numbers>
#include <string>

#include "hoclbf/math/format.hpp"
#include "hoclbf/scvx/scvx.hpp"
#include "solver_impl.hpp"

namespace hoclbf::scvx {

using detail::fail;
using math::format_number;

LandingProblem szmuk_case() {
  LandingProblem p;
  p.name = "szmuk";
  const Eigen::Vector4d upright(1.0, 0.0, 0.0, 0.0);
  p.x_initial = models::Rocket6DoF::make_state(p.vehicle.m_wet, {4.0, 0.0, 4.0}, {-1.0, -2.0, 0.0},
                                               upright, Eigen::Vector3d::Zero());
  p.x_final = models::Rocket6DoF::make_state(p.vehicle.m_dry, Eigen::Vector3d::Zero(),
                                             {0.0, 0.0, -0.1}, upright, Eigen::Vector3d::Zero());
  p.t_f_guess = 3.0;
  // The published problem: its glide-slope cone has the apex at the landing site.
  p.vehicle.glide_slope_ground_radius = 0.0;
  return p;
}

LandingProblem paper60_case() {
  LandingProblem p = szmuk_case();
  p.name = "paper60";
  p.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
  // The HOCLBF scenario's cone (docs/rocket.md §1), so the two compare directly.
  p.vehicle.glide_slope_ground_radius = models::Rocket6DoFParameters{}.glide_slope_ground_radius;
  p.x_initial.segment<3>(models::Rocket6DoF::kPosition) = Eigen::Vector3d(3.0, 3.0, 4.0);
  // The same start as scenarios/rocket_high_velocity_60deg.toml, so the two compare directly.
  p.x_initial.segment<3>(models::Rocket6DoF::kVelocity) = Eigen::Vector3d(0.0, 0.0, -1.5);
  return p;
}

void validate(const LandingProblem& p) {
  models::validate(p.vehicle);
  for (int i = 0; i < kNx; ++i) {
    if (!std::isfinite(p.x_initial(i)))
      fail("LandingProblem.x_initial(" + std::to_string(i) + ")", format_number(p.x_initial(i)),
           "must be finite");
    if (!std::isfinite(p.x_final(i)))
      fail("LandingProblem.x_final(" + std::to_string(i) + ")", format_number(p.x_final(i)),
           "must be finite");
  }
  const double m0 = p.x_initial(models::Rocket6DoF::kMass);
  if (!(m0 > p.vehicle.m_dry))
    fail("LandingProblem.x_initial(0) (mass)", format_number(m0),
         "must be > vehicle.m_dry = " + format_number(p.vehicle.m_dry));
  const double qn = p.x_initial.segment<4>(models::Rocket6DoF::kAttitude).norm();
  if (std::abs(qn - 1.0) > 1e-9)
    fail("LandingProblem.x_initial(7..10) (attitude)", "norm " + format_number(qn),
         "must be a unit quaternion");
  bool q_final_fixed = true;
  for (int i = 0; i < 4; ++i) q_final_fixed &= p.final_fixed[7 + i];
  if (q_final_fixed) {
    const double qf = p.x_final.segment<4>(models::Rocket6DoF::kAttitude).norm();
    if (std::abs(qf - 1.0) > 1e-9)
      fail("LandingProblem.x_final(7..10) (attitude)", "norm " + format_number(qf),
           "must be a unit quaternion");
  }
  if (p.final_yaw_free) {
    const Eigen::Vector4d qf = p.x_final.segment<4>(models::Rocket6DoF::kAttitude);
    if (!q_final_fixed || std::abs(qf(1)) > 1e-12 || std::abs(qf(2)) > 1e-12)
      fail("LandingProblem.final_yaw_free", "true",
           "needs the final attitude imposed and upright (q_1 = q_2 = 0)");
    bool v_fixed = false;
    for (int i = 0; i < 3; ++i) v_fixed |= p.final_fixed[static_cast<std::size_t>(4 + i)];
    const Eigen::Vector3d vf = p.x_final.segment<3>(models::Rocket6DoF::kVelocity);
    if (v_fixed && (std::abs(vf(0)) > 1e-12 || std::abs(vf(1)) > 1e-12))
      fail("LandingProblem.final_yaw_free", "true",
           "needs a vertical imposed final velocity (the body-frame velocity would turn with "
           "the yaw)");
  }
  if (!(p.tilt_max > 0.0 && std::isfinite(p.tilt_max)))
    fail("LandingProblem.tilt_max", format_number(p.tilt_max), "must be > 0 rad");
  if (!(p.t_f_guess > 0.0 && std::isfinite(p.t_f_guess)))
    fail("LandingProblem.t_f_guess", format_number(p.t_f_guess), "must be > 0");
}

void validate(const Settings& s) {
  if (s.K < 3) fail("Settings.K", std::to_string(s.K), "must be >= 3");
  const auto positive = [](const char* field, double v) {
    if (!(v > 0.0 && std::isfinite(v)))
      fail(std::string("Settings.") + field, format_number(v), "must be > 0");
  };
  const auto nonneg = [](const char* field, double v) {
    if (!(v >= 0.0 && std::isfinite(v)))
      fail(std::string("Settings.") + field, format_number(v), "must be >= 0");
  };
  nonneg("w_time", s.w_time);
  nonneg("w_fuel", s.w_fuel);
  positive("w_virtual", s.w_virtual);
  positive("w_trust", s.w_trust);
  positive("w_trust_sigma", s.w_trust_sigma);
  nonneg("w_roll_torque", s.w_roll_torque);
  positive("nu_tol", s.nu_tol);
  positive("delta_tol", s.delta_tol);
  positive("sigma_min", s.sigma_min);
  if (!(s.sigma_max > s.sigma_min && std::isfinite(s.sigma_max)))
    fail("Settings.sigma_max", format_number(s.sigma_max),
         "must be finite and > sigma_min = " + format_number(s.sigma_min));
  if (s.max_iterations < 1)
    fail("Settings.max_iterations", std::to_string(s.max_iterations), "must be >= 1");
  if (s.rk4_substeps < 1)
    fail("Settings.rk4_substeps", std::to_string(s.rk4_substeps), "must be >= 1");
  // The adaptive trust-region parameters are checked whichever mode is selected, so a
  // scenario file that switches modes never meets a latent bad value.
  const auto finite = [](const char* field, double v) {
    if (!std::isfinite(v))
      fail(std::string("Settings.") + field, format_number(v), "must be finite");
  };
  finite("rho0", s.rho0);
  if (!(s.rho1 > s.rho0 && std::isfinite(s.rho1)))
    fail("Settings.rho1", format_number(s.rho1),
         "must be finite and > rho0 = " + format_number(s.rho0));
  if (!(s.rho2 > s.rho1 && std::isfinite(s.rho2)))
    fail("Settings.rho2", format_number(s.rho2),
         "must be finite and > rho1 = " + format_number(s.rho1));
  if (!(s.tr_shrink > 1.0 && std::isfinite(s.tr_shrink)))
    fail("Settings.tr_shrink", format_number(s.tr_shrink), "must be > 1");
  if (!(s.tr_grow >= 1.0 && std::isfinite(s.tr_grow)))
    fail("Settings.tr_grow", format_number(s.tr_grow), "must be >= 1");
  positive("tr_radius_min", s.tr_radius_min);
  if (!(s.tr_radius_max >= s.tr_radius_min && std::isfinite(s.tr_radius_max)))
    fail("Settings.tr_radius_max", format_number(s.tr_radius_max),
         "must be finite and >= tr_radius_min = " + format_number(s.tr_radius_min));
  if (!(s.tr_radius0 >= s.tr_radius_min && s.tr_radius0 <= s.tr_radius_max))
    fail("Settings.tr_radius0", format_number(s.tr_radius0),
         "must lie in [tr_radius_min, tr_radius_max] = [" + format_number(s.tr_radius_min) + ", " +
             format_number(s.tr_radius_max) + "]");
  positive("cost_tol", s.cost_tol);
  positive("al_w0", s.al_w0);
  if (!(s.al_beta >= 1.0 && std::isfinite(s.al_beta)))
    fail("Settings.al_beta", format_number(s.al_beta), "must be >= 1");
  if (!(s.al_w_max >= s.al_w0 && std::isfinite(s.al_w_max)))
    fail("Settings.al_w_max", format_number(s.al_w_max),
         "must be finite and >= al_w0 = " + format_number(s.al_w0));
  if (!(s.al_gamma > 0.0 && s.al_gamma < 1.0))
    fail("Settings.al_gamma", format_number(s.al_gamma), "must lie in (0, 1)");
  positive("opt_tol", s.opt_tol);
  positive("feas_tol", s.feas_tol);
  positive("polish_feas_tol", s.polish_feas_tol);
  positive("path_tol", s.path_tol);
  positive("terminal_tol", s.terminal_tol);
  nonneg("path_margin", s.path_margin);
  if (s.max_path_rounds < 0)
    fail("Settings.max_path_rounds", std::to_string(s.max_path_rounds), "must be >= 0");
  if (s.max_polish_iterations < 1)
    fail("Settings.max_polish_iterations", std::to_string(s.max_polish_iterations), "must be >= 1");
  if (s.path_check_samples < 1)
    fail("Settings.path_check_samples", std::to_string(s.path_check_samples), "must be >= 1");
}

std::string_view to_string(TrustRegion trust_region) {
  switch (trust_region) {
    case TrustRegion::Penalty:
      return "penalty";
    case TrustRegion::Adaptive:
      return "adaptive";
    case TrustRegion::AdaptiveRadius:
      return "adaptive_radius";
    case TrustRegion::AugmentedLagrangian:
      return "augmented_lagrangian";
  }
  return "penalty";
}

std::string_view to_string(Status status) {
  switch (status) {
    case Status::Unsolved:
      return "unsolved";
    case Status::Converged:
      return "converged";
    case Status::MaxIterations:
      return "max_iterations";
    case Status::SocpFailed:
      return "socp_failed";
    case Status::DiscretisationFailed:
      return "discretisation_failed";
    case Status::PathViolation:
      return "path_violation";
    case Status::TerminalMiss:
      return "terminal_miss";
  }
  return "unsolved";
}

}  // namespace hoclbf::scvx
