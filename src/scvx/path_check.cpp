// The continuous-time check of SCvx* (docs/scvx.md §3.3): the path constraints between the
// nodes on the single-shooting re-integration of the FOH input, with the integrator and
// tolerances of reintegrate().
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "solver_impl.hpp"

namespace hoclbf::scvx {

namespace {
using R = models::Rocket6DoF;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Samples closer than this to their bound are refined: between two of the (≥ 16) sub-samples
// of an interval a smooth margin moves by far less.
constexpr double kRefineBelow = 1e-2;
constexpr int kGoldenSteps = 40;
}  // namespace

double PathCheck::worst() const noexcept {
  return std::max({mass, glide_slope, rate, thrust_max, thrust_min, gimbal, roll_torque, tilt});
}

namespace detail {

math::Dopri5Settings reintegration_settings(int K) {
  math::Dopri5Settings ds;
  ds.rtol = 1e-10;
  ds.atol = 1e-12;
  ds.h_max = 0.5 / static_cast<double>(K - 1);
  return ds;
}

PathChecker::PathChecker(const LandingProblem& problem, int K, int samples)
    : problem_(problem),
      model_(problem.vehicle),
      K_(K),
      M_(samples),
      ode_(kNx, reintegration_settings(K)),
      ode_refine_(kNx, reintegration_settings(K)),
      xs_(kNx, samples + 1),
      violation_(kRows, K - 1) {
  const auto& v = problem.vehicle;
  glide_ = v.glide_slope < std::numbers::pi / 2.0;
  tan_glide_ = glide_ ? std::tan(v.glide_slope) : 0.0;
  apex_depth_ = models::glide_slope_apex_depth(v);
  tilt_ = problem.tilt_max < std::numbers::pi / 2.0;
  cos_tilt_max_ = std::cos(problem.tilt_max);
  r_final_fixed_ = true;
  for (int i = 0; i < 3; ++i)
    r_final_fixed_ &= problem.final_fixed[static_cast<std::size_t>(R::kPosition + i)];
}

// Signed margin (≥ 0: satisfied) of state constraint `row` at x; +∞ when inactive.
double PathChecker::margin(int row, const StateVector& x, bool at_end) const noexcept {
  const auto& v = problem_.vehicle;
  switch (row) {
    case kRate:
      return v.omega_max - x.segment<3>(R::kRate).norm();
    case kGlide: {
      // The last sample of an imposed landing site is the apex itself (terminal_error's).
      if (!glide_ || (at_end && r_final_fixed_)) return kInf;
      const Eigen::Vector3d e =
          x.segment<3>(R::kPosition) - problem_.x_final.segment<3>(R::kPosition);
      return tan_glide_ * (e(2) + apex_depth_) - e.head<2>().norm();
    }
    case kTilt: {
      if (!tilt_) return kInf;
      const Eigen::Vector4d q = x.segment<4>(R::kAttitude);
      const double c = (q(0) * q(0) + q(3) * q(3) - q(1) * q(1) - q(2) * q(2)) / q.squaredNorm();
      return c - cos_tilt_max_;
    }
    default:
      return x(R::kMass) - v.m_dry;
  }
}

bool PathChecker::run(const Eigen::MatrixXd& U, double sigma, PathCheck& out) noexcept {
  out = PathCheck{};
  violation_.setConstant(-kInf);
  const auto& v = problem_.vehicle;
  const double dtau = 1.0 / static_cast<double>(K_ - 1);
  const double cos_gimbal = std::cos(v.gimbal_max);
  StateVector x = problem_.x_initial;
  ode_.reset();
  for (int k = 0; k + 1 < K_; ++k) {
    const double tau_k = static_cast<double>(k) * dtau;
    const InputVector u0 = U.col(k), u1 = U.col(k + 1);
    const auto rhs = [&](double tau, const StateVector& xs, StateVector& dx) {
      const double lp = std::clamp((tau - tau_k) / dtau, 0.0, 1.0);
      const InputVector u = (1.0 - lp) * u0 + lp * u1;
      model_.dynamics(xs, u, dx);
      dx *= sigma;
    };
    const auto tau_of = [&](int j) {
      return j == M_ ? static_cast<double>(k + 1) * dtau
                     : tau_k + dtau * static_cast<double>(j) / static_cast<double>(M_);
    };
    xs_.col(0) = x;
    for (int j = 1; j <= M_; ++j) {
      const auto res = ode_.integrate(rhs, tau_of(j - 1), tau_of(j), x);
      if (res.status != math::IntegratorStatus::Success || !x.allFinite()) return false;
      xs_.col(j) = x;
    }
    const bool last = k + 2 == K_;
    for (const int row : {kRate, kGlide, kTilt, kMass}) {
      int j_min = 0;
      double m_min = kInf;
      for (int j = 0; j <= M_; ++j) {
        const double m = margin(row, xs_.col(j), last && j == M_);
        if (m < m_min) {
          m_min = m;
          j_min = j;
        }
      }
      if (row != kMass && m_min < kRefineBelow) {
        // Golden-section search for the smallest margin on the two sub-intervals around the
        // worst sample, each point integrated from the sample before the bracket.
        const int j_lo = std::max(0, j_min - 1);
        const double t_lo = tau_of(j_lo);
        const auto f = [&](double tau) {
          StateVector y = xs_.col(j_lo);
          ode_refine_.reset();
          const auto res = ode_refine_.integrate(rhs, t_lo, tau, y);
          if (res.status != math::IntegratorStatus::Success) return -kInf;
          return margin(row, y, false);
        };
        const double g = (std::sqrt(5.0) - 1.0) / 2.0;
        double a = t_lo, b = tau_of(std::min(M_, j_min + 1));
        double c = b - g * (b - a), d = a + g * (b - a);
        double fc = f(c), fd = f(d);
        for (int i = 0; i < kGoldenSteps; ++i) {
          if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
          } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
          }
        }
        m_min = std::min({m_min, fc, fd});
      }
      violation_(row, k) = -m_min;
    }
    // Inputs: the FOH segment T(s) = T₀ + s (T₁ − T₀) exactly. ‖T‖ is convex (largest at an
    // end), T_z − cos δ‖T‖ concave (smallest at an end), ‖T‖ smallest at the segment's point
    // closest to the origin.
    const Eigen::Vector3d T0 = u0.segment<3>(R::kThrust), T1 = u1.segment<3>(R::kThrust);
    const Eigen::Vector3d dT = T1 - T0;
    const double dd = dT.squaredNorm();
    const double s = dd > 0.0 ? std::clamp(-T0.dot(dT) / dd, 0.0, 1.0) : 0.0;
    violation_(kThrustMin, k) = v.T_min - (T0 + s * dT).norm();
    out.thrust_max = std::max({out.thrust_max, T0.norm() - v.T_max, T1.norm() - v.T_max});
    out.gimbal =
        std::max({out.gimbal, cos_gimbal * T0.norm() - T0(2), cos_gimbal * T1.norm() - T1(2)});
    out.roll_torque = std::max({out.roll_torque, std::abs(u0(R::kRollTorque)) - v.roll_torque_max,
                                std::abs(u1(R::kRollTorque)) - v.roll_torque_max});
    out.rate = std::max(out.rate, violation_(kRate, k));
    out.glide_slope = std::max(out.glide_slope, violation_(kGlide, k));
    out.tilt = std::max(out.tilt, violation_(kTilt, k));
    out.mass = std::max(out.mass, violation_(kMass, k));
    out.thrust_min = std::max(out.thrust_min, violation_(kThrustMin, k));
  }
  out.terminal = terminal_error(problem_, x);
  out.finite = true;
  return true;
}

}  // namespace detail

PathCheck check_path(const LandingProblem& problem, const Eigen::MatrixXd& U, double sigma,
                     int samples_per_interval) {
  if (samples_per_interval < 1 || U.rows() != kNu || U.cols() < 2 || !(sigma > 0.0))
    throw std::invalid_argument("check_path: needs U 4×K (K ≥ 2), σ > 0 and samples ≥ 1");
  detail::PathChecker checker(problem, static_cast<int>(U.cols()), samples_per_interval);
  PathCheck out;
  checker.run(U, sigma, out);
  return out;
}

}  // namespace hoclbf::scvx
