// The rocket's online SCvx planner (docs/rocket.md §3.3): plans from the sensed state,
// warm-started from the previous plan, activated after the modelled latency.
#include "hoclbf/scvx/rocket_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "hoclbf/math/format.hpp"
#include "hoclbf/math/quaternion.hpp"

namespace hoclbf::scvx {

namespace {

using models::Rocket6DoF;

[[noreturn]] void bad(const std::string& field, double value, const std::string& why) {
  throw std::invalid_argument("RocketPlannerSettings." + field + " = " +
                              math::format_number(value) + ": " + why);
}

// Node interval and weight of time t on a plan of K nodes over [t0, t0 + σ] (clamped).
void locate(const RocketPlan& p, double t, Eigen::Index& k, double& w) noexcept {
  const Eigen::Index K = p.X.cols();
  const double s = std::clamp((t - p.t0) / p.sigma, 0.0, 1.0) * static_cast<double>(K - 1);
  k = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(s)), K - 2);
  w = s - static_cast<double>(k);
}

}  // namespace

void validate(const RocketPlannerSettings& s) {
  if (!(s.replan_period > 0.0) || !std::isfinite(s.replan_period))
    bad("replan_period", s.replan_period, "must be finite and > 0");
  if (!(s.replan_latency >= 0.0) || !(s.replan_latency <= s.replan_period))
    bad("replan_latency", s.replan_latency,
        "must lie in [0, replan_period = " + math::format_number(s.replan_period) + "]");
  if (!(s.min_horizon >= 0.0) || !std::isfinite(s.min_horizon))
    bad("min_horizon", s.min_horizon, "must be finite and >= 0");
  if (!(s.thrust_margin >= 0.0 && s.thrust_margin < 1.0))
    bad("thrust_margin", s.thrust_margin, "must lie in [0, 1)");
  if (!(s.tilt_max > 0.0)) bad("tilt_max", s.tilt_max, "must be > 0");
  if (!(s.t_f_guess > 0.0) || !std::isfinite(s.t_f_guess))
    bad("t_f_guess", s.t_f_guess, "must be finite and > 0");
  validate(s.scvx);
}

void RocketPlan::sample(double t, models::RocketPlanSample& out) const noexcept {
  Eigen::Index k = 0;
  double w = 0.0;
  locate(*this, t, k, w);
  out.r = (1.0 - w) * r_I.col(k) + w * r_I.col(k + 1);
  out.v = (1.0 - w) * v_I.col(k) + w * v_I.col(k + 1);
  out.thrust_I = (1.0 - w) * thrust_I.col(k) + w * thrust_I.col(k + 1);
  out.m = (1.0 - w) * m(k) + w * m(k + 1);
  out.q = (1.0 - w) * X.col(k).segment<4>(Rocket6DoF::kAttitude) +
          w * X.col(k + 1).segment<4>(Rocket6DoF::kAttitude);
  out.q.normalize();
  out.omega = (1.0 - w) * X.col(k).segment<3>(Rocket6DoF::kRate) +
              w * X.col(k + 1).segment<3>(Rocket6DoF::kRate);
  out.thrust_B = (1.0 - w) * U.col(k).head<3>() + w * U.col(k + 1).head<3>();
}

RocketPlanner::RocketPlanner(const models::Rocket6DoFParameters& vehicle,
                             const Eigen::Vector3d& r_f, const Eigen::Vector3d& v_f,
                             const RocketPlannerSettings& settings)
    : vehicle_(vehicle), r_f_(r_f), v_f_(v_f), settings_(settings) {
  validate(settings_);
  models::validate(vehicle_);
  records_.reserve(64);
  switches_.reserve(64);
}

LandingProblem RocketPlanner::problem_from(const Eigen::VectorXd& x, double t_f_guess) const {
  LandingProblem p;
  p.name = "online_plan";
  p.vehicle = vehicle_;
  p.vehicle.T_max *= 1.0 - settings_.thrust_margin;
  if (x.size() != kNx)
    throw std::invalid_argument("RocketPlanner: the state has " + std::to_string(x.size()) +
                                " entries, the rocket's " + std::to_string(kNx));
  p.x_initial = x;
  // A start tilted past the plan's limit (the tracking law overshoots it by a little) would
  // make the first node infeasible: plan from the nearest attitude on the limit, same roll,
  // same inertial velocity.
  if (settings_.tilt_max < std::numbers::pi / 2.0) {
    Eigen::Vector4d q = x.segment<4>(Rocket6DoF::kAttitude).normalized();
    const double xy_max = std::sqrt((1.0 - std::cos(settings_.tilt_max)) / 2.0) * (1.0 - 1e-6);
    const double xy = std::hypot(q(1), q(2));
    if (xy > xy_max) {
      const Eigen::Vector3d v_I = math::dcm(q) * x.segment<3>(Rocket6DoF::kVelocity).eval();
      const double wz = std::hypot(q(0), q(3));
      const double s_xy = xy_max / xy;
      const double s_wz = wz > 0.0 ? std::sqrt(1.0 - xy_max * xy_max) / wz : 0.0;
      q = Eigen::Vector4d(q(0) * s_wz, q(1) * s_xy, q(2) * s_xy, q(3) * s_wz);
      p.x_initial.segment<4>(Rocket6DoF::kAttitude) = q;
      p.x_initial.segment<3>(Rocket6DoF::kVelocity) = math::dcm(q).transpose() * v_I;
    }
  }
  p.x_final = Rocket6DoF::make_state(vehicle_.m_dry, r_f_, v_f_,
                                     Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  p.final_fixed.fill(true);
  p.final_fixed[Rocket6DoF::kMass] = false;
  p.tilt_max = settings_.tilt_max;
  p.t_f_guess = t_f_guess;
  return p;
}

RocketPlan RocketPlanner::plan_from(double t, const Eigen::VectorXd& x, const RocketPlan* guess,
                                    RocketReplanRecord& record) noexcept {
  const auto start = std::chrono::steady_clock::now();
  RocketPlan plan;
  record.t_request = t;
  record.t_active = std::numeric_limits<double>::quiet_NaN();
  record.status = Status::Unsolved;
  try {
    const bool warm = guess != nullptr && guess->valid() && guess->t_end() > t;
    // The remaining time of the previous plan, or the pre-flight guess.
    const double sigma0 =
        warm ? std::max(guess->t_end() - t, settings_.scvx.sigma_min) : settings_.t_f_guess;
    solver_.setup(problem_from(x, sigma0), settings_.scvx);
    const int K = settings_.scvx.K;
    const Result* r = nullptr;
    if (warm) {
      // The previous plan from t on, resampled onto the new nodes (first-order hold), the
      // first node the current state.
      Eigen::MatrixXd X0(kNx, K), U0(kNu, K);
      for (int j = 0; j < K; ++j) {
        const double tj = t + sigma0 * static_cast<double>(j) / static_cast<double>(K - 1);
        Eigen::Index k = 0;
        double w = 0.0;
        locate(*guess, tj, k, w);
        X0.col(j) = (1.0 - w) * guess->X.col(k) + w * guess->X.col(k + 1);
        U0.col(j) = (1.0 - w) * guess->U.col(k) + w * guess->U.col(k + 1);
        X0.col(j).segment<4>(Rocket6DoF::kAttitude).normalize();
      }
      X0.col(0) = x;
      r = &solver_.solve(X0, U0, sigma0);
    } else {
      r = &solver_.solve();
    }
    record.warm = warm;
    record.status = r->status;
    record.iterations = r->iterations;
    record.sigma = r->sigma;
    if (r->status == Status::Converged) {
      plan.t0 = t;
      plan.sigma = r->sigma;
      plan.X = r->X;
      plan.U = r->U;
      plan.r_I.resize(3, K);
      plan.v_I.resize(3, K);
      plan.thrust_I.resize(3, K);
      plan.m.resize(K);
      for (int k = 0; k < K; ++k) {
        const Eigen::Matrix3d c_ib = math::dcm(plan.X.col(k).segment<4>(Rocket6DoF::kAttitude));
        plan.r_I.col(k) = plan.X.col(k).segment<3>(Rocket6DoF::kPosition);
        plan.v_I.col(k) = c_ib * plan.X.col(k).segment<3>(Rocket6DoF::kVelocity);
        plan.thrust_I.col(k) = c_ib * plan.U.col(k).head<3>();
        plan.m(k) = plan.X(Rocket6DoF::kMass, k);
      }
    }
  } catch (const std::exception&) {
    // An invalid problem (e.g. a sensed mass at or below m_dry): no plan from this state.
    plan = RocketPlan{};
  }
  record.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return plan;
}

void RocketPlanner::reset(const Eigen::VectorXd&) noexcept {
  active_ = RocketPlan{};
  pending_ = RocketPlan{};
  started_ = false;
  requests_ = 0;
  next_request_ = 0.0;
  records_.clear();
  switches_.clear();
}

void RocketPlanner::note_in_force(double t) {
  const int id = active_.valid() && t <= active_.t_end() ? active_.id : -1;
  if (switches_.empty() || switches_.back().id != id) switches_.push_back({t, id});
}

void RocketPlanner::prepare(double t, const Eigen::VectorXd& x) noexcept {
  try {
    if (pending_.valid() && t >= pending_at_) {
      active_ = std::move(pending_);
      pending_ = RocketPlan{};
    }
    if (!started_ || t >= next_request_) {
      // The latest plan known to the planner (one still waiting out its latency included).
      const RocketPlan* latest =
          pending_.valid() ? &pending_ : (active_.valid() ? &active_ : nullptr);
      const bool wanted = latest == nullptr || latest->t_end() - t > settings_.min_horizon;
      next_request_ = t + settings_.replan_period;
      if (wanted) {
        RocketReplanRecord rec;
        rec.id = requests_++;
        RocketPlan plan = plan_from(t, x, latest, rec);
        if (plan.valid()) {
          plan.id = rec.id;
          // The pre-flight plan flies at once; a re-plan after the latency.
          const double at = started_ ? t + settings_.replan_latency : t;
          rec.t_active = at;
          if (at <= t) {
            active_ = std::move(plan);
            pending_ = RocketPlan{};
          } else {
            pending_ = std::move(plan);
            pending_at_ = at;
          }
        }
        records_.push_back(rec);
      }
      started_ = true;
    }
    note_in_force(t);
  } catch (const std::exception&) {
    // Out of memory in the bookkeeping: the plan in force stays.
  }
}

bool RocketPlanner::sample(double t, models::RocketPlanSample& out) const noexcept {
  if (!active_.valid() || t < active_.t0 || t > active_.t_end()) return false;
  active_.sample(t, out);
  return true;
}

}  // namespace hoclbf::scvx
