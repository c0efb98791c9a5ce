// hoclbf::math — ODE integrators for closed-loop propagation (docs/method.md §6)
//
// Rk4<X>      classical fixed-step 4th-order Runge–Kutta.
// Dopri5<X>   adaptive Dormand–Prince 5(4) with FSAL, mixed absolute/relative error control
//             and a safety-factor step-size controller (the "adaptive RK" the paper suggests).
//
// X is an Eigen column vector (fixed size, or Eigen::VectorXd sized at construction). The
// right-hand side is any callable `void(double t, const X& x, X& dxdt)`. The workspace is
// allocated in the constructor; integrate() allocates nothing and never throws: failures
// (non-finite state, step size under the minimum, too many steps) come back as a status.
// An optional observer `void(double t, const X& x)` — or `bool(double t, const X& x)`,
// returning false to stop — sees every accepted sub-step, so a simulator can evaluate its
// safety functions at the integrator's own steps.
//
// Usage:
//   hoclbf::math::Dopri5<Eigen::VectorXd> ode(n, {.rtol = 1e-8, .atol = 1e-10});
//   auto rhs = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& dx) { dx = -x; };
//   Eigen::VectorXd x = x0;
//   auto r = ode.integrate(rhs, 0.0, 1.0, x, [&](double t, const Eigen::VectorXd& xs) { ... });
//   if (r.status != hoclbf::math::IntegratorStatus::Success) { ... }   // x holds x(r.t)
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

namespace hoclbf::math {

enum class IntegratorStatus {
  Success,           ///< reached t1
  NonFiniteState,    ///< the initial state or the rhs there is NaN/Inf, or no finite step found
  StepSizeTooSmall,  ///< the error controller asked for a step below Dopri5Settings::h_min
  MaxStepsExceeded,  ///< more than Dopri5Settings::max_steps attempts
  InvalidArgument,   ///< t1 < t0, non-positive step, or a state of the wrong size
  StoppedByObserver  ///< the observer returned false
};

/// Human-readable status name ("success", "non-finite state", ...).
const char* to_string(IntegratorStatus status) noexcept;

/// Outcome of one integrate() call. On failure, x holds the last accepted state and t its
/// time: the state is never overwritten with a non-finite value.
struct IntegrationResult {
  IntegratorStatus status = IntegratorStatus::Success;
  double t = 0.0;            ///< time reached
  long accepted_steps = 0;   ///< accepted (sub-)steps
  long rejected_steps = 0;   ///< steps rejected by the error test or for a non-finite stage
  long rhs_evaluations = 0;  ///< calls of the right-hand side
  double last_step = 0.0;    ///< size of the last accepted step
  double max_error = 0.0;    ///< largest scaled error norm of an accepted step (Dopri5)
};

namespace detail {
struct NoObserver {
  template <class X>
  void operator()(double, const X&) const noexcept {}
};

/// Calls the observer; a `bool` observer may return false to stop the integration.
template <class Observer, class X>
bool notify(Observer& observer, double t, const X& x) {
  if constexpr (std::is_same_v<std::invoke_result_t<Observer&, double, const X&>, bool>) {
    return observer(t, x);
  } else {
    observer(t, x);
    return true;
  }
}

template <class X>
X make_state(Eigen::Index n) {
  if constexpr (X::RowsAtCompileTime == Eigen::Dynamic) {
    return X::Zero(std::max<Eigen::Index>(n, 0));  // a dynamic X needs its size
  } else {
    return X::Zero();
  }
}
}  // namespace detail

/// Classical 4th-order Runge–Kutta with a fixed step.
template <class X>
class Rk4 {
 public:
  using State = X;

  /// n: state dimension (ignored for fixed-size X). Allocates the workspace.
  explicit Rk4(Eigen::Index n = X::RowsAtCompileTime)
      : k1_(detail::make_state<X>(n)),
        k2_(detail::make_state<X>(n)),
        k3_(detail::make_state<X>(n)),
        k4_(detail::make_state<X>(n)),
        tmp_(detail::make_state<X>(n)) {}

  Eigen::Index size() const noexcept { return k1_.size(); }

  /// One step of size h from (t, x); x is overwritten only if the new state is finite.
  template <class Rhs>
  IntegrationResult step(Rhs&& rhs, double t, X& x, double h) {
    IntegrationResult r;
    r.t = t;
    if (x.size() != size() || !(h > 0.0) || !std::isfinite(h)) {
      r.status = IntegratorStatus::InvalidArgument;
      return r;
    }
    if (!x.allFinite()) {
      r.status = IntegratorStatus::NonFiniteState;
      return r;
    }
    take_step(rhs, t, x, h);
    r.rhs_evaluations = 4;
    if (!tmp_.allFinite()) {
      r.status = IntegratorStatus::NonFiniteState;
      r.rejected_steps = 1;
      return r;
    }
    x = tmp_;
    r.t = t + h;
    r.accepted_steps = 1;
    r.last_step = h;
    return r;
  }

  /// Integrates from t0 to t1 in ceil((t1 − t0)/h_max) equal steps (h_max > 0), calling
  /// observer(t, x) after each one.
  template <class Rhs, class Observer = detail::NoObserver>
  IntegrationResult integrate(Rhs&& rhs, double t0, double t1, X& x, double h_max,
                              Observer&& observer = {}) {
    IntegrationResult r;
    r.t = t0;
    if (x.size() != size() || !(t1 >= t0) || !(h_max > 0.0) || !std::isfinite(t1 - t0)) {
      r.status = IntegratorStatus::InvalidArgument;
      return r;
    }
    if (!x.allFinite()) {
      r.status = IntegratorStatus::NonFiniteState;
      return r;
    }
    const double span = t1 - t0;
    if (span == 0.0) return r;
    // The small allowance stops (t1 − t0)/h = 10.000000001 from costing an 11th step.
    const long n = std::max(1L, static_cast<long>(std::ceil(span / h_max * (1.0 - 1e-12))));
    const double h = span / static_cast<double>(n);
    for (long i = 0; i < n; ++i) {
      const double t = t0 + static_cast<double>(i) * h;
      take_step(rhs, t, x, h);
      r.rhs_evaluations += 4;
      if (!tmp_.allFinite()) {
        r.status = IntegratorStatus::NonFiniteState;
        ++r.rejected_steps;
        return r;
      }
      x = tmp_;
      // The last step lands on t1 exactly, not on t0 + n·h with its rounding.
      r.t = (i + 1 == n) ? t1 : t0 + static_cast<double>(i + 1) * h;
      ++r.accepted_steps;
      r.last_step = h;
      if (!detail::notify(observer, r.t, x)) {
        r.status = IntegratorStatus::StoppedByObserver;
        return r;
      }
    }
    return r;
  }

 private:
  // Leaves the new state in tmp_.
  template <class Rhs>
  void take_step(Rhs& rhs, double t, const X& x, double h) {
    const double half = 0.5 * h;
    rhs(t, x, k1_);
    tmp_ = x + half * k1_;
    rhs(t + half, tmp_, k2_);
    tmp_ = x + half * k2_;
    rhs(t + half, tmp_, k3_);
    tmp_ = x + h * k3_;
    rhs(t + h, tmp_, k4_);
    tmp_ = x + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }

  X k1_, k2_, k3_, k4_, tmp_;
};

/// Settings of the adaptive integrator. The local error estimate e = x5 − x4 is accepted when
///   err = sqrt( (1/n) Σ_i ( e_i / (atol + rtol · max(|x_i|, |x_new,i|)) )² ) ≤ 1,
/// and the next step is h · clamp(safety · err^(−1/5), min_factor, max_factor) (no growth
/// right after a rejection) — Hairer, Nørsett & Wanner, Solving ODEs I, §II.4.
struct Dopri5Settings {
  double rtol = 1e-6;
  double atol = 1e-9;
  double safety = 0.9;
  double min_factor = 0.2;  ///< smallest step ratio per step
  double max_factor = 5.0;  ///< largest step ratio per step
  double h_initial = 0.0;   ///< first step; 0 = automatic (Hairer's starting-step rule)
  double h_min = 1e-12;     ///< smaller requested steps end with StepSizeTooSmall
  double h_max = std::numeric_limits<double>::infinity();
  long max_steps = 100000;  ///< accepted + rejected step attempts per integrate() call
};

/// Adaptive Dormand–Prince 5(4). The step size carries over between integrate() calls (a
/// closed loop calls it once per control period), unless reset() is called.
template <class X>
class Dopri5 {
 public:
  using State = X;

  /// n: state dimension (ignored for fixed-size X). Allocates the workspace.
  explicit Dopri5(Eigen::Index n = X::RowsAtCompileTime, const Dopri5Settings& settings = {})
      : settings_(settings),
        k1_(detail::make_state<X>(n)),
        k2_(detail::make_state<X>(n)),
        k3_(detail::make_state<X>(n)),
        k4_(detail::make_state<X>(n)),
        k5_(detail::make_state<X>(n)),
        k6_(detail::make_state<X>(n)),
        k7_(detail::make_state<X>(n)),
        tmp_(detail::make_state<X>(n)),
        x_new_(detail::make_state<X>(n)) {}

  Eigen::Index size() const noexcept { return k1_.size(); }
  const Dopri5Settings& settings() const noexcept { return settings_; }
  void set_settings(const Dopri5Settings& s) noexcept { settings_ = s; }
  /// Forget the step size carried over from the previous call.
  void reset() noexcept { h_next_ = 0.0; }
  /// The step size the next integrate() call starts with (0 = automatic).
  double next_step() const noexcept { return h_next_; }

  /// Integrates x from t0 to t1 (t1 ≥ t0), calling observer(t, x) after each accepted
  /// sub-step (the last one at t1 exactly).
  template <class Rhs, class Observer = detail::NoObserver>
  IntegrationResult integrate(Rhs&& rhs, double t0, double t1, X& x, Observer&& observer = {}) {
    const Dopri5Settings& s = settings_;
    IntegrationResult r;
    r.t = t0;
    if (x.size() != size() || !(t1 >= t0) || !std::isfinite(t1 - t0)) {
      r.status = IntegratorStatus::InvalidArgument;
      return r;
    }
    if (!x.allFinite()) {
      r.status = IntegratorStatus::NonFiniteState;
      return r;
    }
    if (t1 == t0) return r;

    rhs(t0, x, k1_);
    ++r.rhs_evaluations;
    if (!k1_.allFinite()) {
      r.status = IntegratorStatus::NonFiniteState;
      return r;
    }
    const double h_max = std::min(s.h_max, t1 - t0);
    double h = s.h_initial > 0.0 ? s.h_initial : h_next_;
    if (!(h > 0.0)) h = initial_step(rhs, t0, x, t1 - t0, r);
    h = std::clamp(h, std::min(s.h_min, h_max), h_max);

    double t = t0;
    bool last_rejected = false;
    long attempts = 0;
    while (t < t1) {
      if (++attempts > s.max_steps) {
        r.status = IntegratorStatus::MaxStepsExceeded;
        break;
      }
      // Stretch the step to t1 when it would leave a sliver smaller than 1 % of h.
      const double h_planned = h;
      bool lands_on_t1 = false;
      if (t + 1.01 * h >= t1) {
        h = t1 - t;
        lands_on_t1 = true;
      }
      trial_step(rhs, t, x, h);
      r.rhs_evaluations += 6;
      const double err = error_norm(x);
      if (!std::isfinite(err) || !x_new_.allFinite() || !k7_.allFinite()) {
        // A non-finite stage: retreat hard, as far as h_min allows.
        ++r.rejected_steps;
        last_rejected = true;
        h *= s.min_factor;
        if (h < s.h_min) {
          r.status = IntegratorStatus::NonFiniteState;
          break;
        }
        continue;
      }
      if (err <= 1.0) {
        t = lands_on_t1 ? t1 : t + h;
        x = x_new_;     // a copy, not a swap: the caller's buffer (and views of it) stays valid
        k1_.swap(k7_);  // FSAL: the last stage is the first of the next step
        ++r.accepted_steps;
        r.last_step = h;
        r.max_error = std::max(r.max_error, err);
        r.t = t;
        double factor = err > 0.0 ? s.safety * std::pow(err, -0.2) : s.max_factor;
        factor = std::clamp(factor, s.min_factor, last_rejected ? 1.0 : s.max_factor);
        last_rejected = false;
        // A step shortened to land on t1 says little about the step the problem allows: if
        // it passed with margin, the next call starts from the step planned before cutting.
        const bool shortened = lands_on_t1 && h < h_planned;
        h_next_ = std::min(shortened && factor >= 1.0 ? h_planned : h * factor, s.h_max);
        h = std::min(h * factor, h_max);
        if (!detail::notify(observer, t, x)) {
          r.status = IntegratorStatus::StoppedByObserver;
          break;
        }
        // Accepted steps may shrink too (factor < 1): near a singularity they would crawl
        // towards it forever, so the floor applies to them as to rejections.
        if (t < t1 && h < s.h_min && t + h < t1) {
          r.status = IntegratorStatus::StepSizeTooSmall;
          break;
        }
      } else {
        ++r.rejected_steps;
        last_rejected = true;
        h *= std::max(s.min_factor, s.safety * std::pow(err, -0.2));
        if (h < s.h_min) {
          r.status = IntegratorStatus::StepSizeTooSmall;
          break;
        }
      }
    }
    return r;
  }

 private:
  // Dormand–Prince 5(4) tableau (Hairer, Nørsett & Wanner, Table II.5.2).
  static constexpr double c2 = 1.0 / 5.0, c3 = 3.0 / 10.0, c4 = 4.0 / 5.0, c5 = 8.0 / 9.0;
  static constexpr double a21 = 1.0 / 5.0;
  static constexpr double a31 = 3.0 / 40.0, a32 = 9.0 / 40.0;
  static constexpr double a41 = 44.0 / 45.0, a42 = -56.0 / 15.0, a43 = 32.0 / 9.0;
  static constexpr double a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0,
                          a54 = -212.0 / 729.0;
  static constexpr double a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0,
                          a64 = 49.0 / 176.0, a65 = -5103.0 / 18656.0;
  // 5th-order weights (also row 7 of the tableau, hence FSAL); b2 = 0.
  static constexpr double b1 = 35.0 / 384.0, b3 = 500.0 / 1113.0, b4 = 125.0 / 192.0,
                          b5 = -2187.0 / 6784.0, b6 = 11.0 / 84.0;
  // e = b − b̂ (difference of the 5th- and embedded 4th-order weights).
  static constexpr double e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0,
                          e5 = -17253.0 / 339200.0, e6 = 22.0 / 525.0, e7 = -1.0 / 40.0;

  // Stages 2–7 from k1_ at (t, x); leaves the 5th-order solution in x_new_, f(t+h, x_new_)
  // in k7_ and the error estimate in tmp_.
  template <class Rhs>
  void trial_step(Rhs& rhs, double t, const X& x, double h) {
    tmp_ = x + (h * a21) * k1_;
    rhs(t + c2 * h, tmp_, k2_);
    tmp_ = x + h * (a31 * k1_ + a32 * k2_);
    rhs(t + c3 * h, tmp_, k3_);
    tmp_ = x + h * (a41 * k1_ + a42 * k2_ + a43 * k3_);
    rhs(t + c4 * h, tmp_, k4_);
    tmp_ = x + h * (a51 * k1_ + a52 * k2_ + a53 * k3_ + a54 * k4_);
    rhs(t + c5 * h, tmp_, k5_);
    tmp_ = x + h * (a61 * k1_ + a62 * k2_ + a63 * k3_ + a64 * k4_ + a65 * k5_);
    rhs(t + h, tmp_, k6_);
    x_new_ = x + h * (b1 * k1_ + b3 * k3_ + b4 * k4_ + b5 * k5_ + b6 * k6_);
    rhs(t + h, x_new_, k7_);
    tmp_ = h * (e1 * k1_ + e3 * k3_ + e4 * k4_ + e5 * k5_ + e6 * k6_ + e7 * k7_);
  }

  double error_norm(const X& x) const {
    const Dopri5Settings& s = settings_;
    double sum = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double scale = s.atol + s.rtol * std::max(std::abs(x(i)), std::abs(x_new_(i)));
      const double e = tmp_(i) / scale;
      sum += e * e;
    }
    return std::sqrt(sum / static_cast<double>(x.size()));
  }

  // Hairer's starting-step rule (Solving ODEs I, §II.4): h from the sizes of x, f(x) and a
  // difference estimate of the second derivative; costs one rhs evaluation.
  template <class Rhs>
  double initial_step(Rhs& rhs, double t0, const X& x, double span, IntegrationResult& r) {
    const Dopri5Settings& s = settings_;
    double d0 = 0.0, d1 = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double sc = s.atol + s.rtol * std::abs(x(i));
      d0 += (x(i) / sc) * (x(i) / sc);
      d1 += (k1_(i) / sc) * (k1_(i) / sc);
    }
    const double n = static_cast<double>(x.size());
    d0 = std::sqrt(d0 / n);
    d1 = std::sqrt(d1 / n);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, span);
    tmp_ = x + h0 * k1_;
    rhs(t0 + h0, tmp_, k2_);
    ++r.rhs_evaluations;
    double d2 = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double sc = s.atol + s.rtol * std::abs(x(i));
      const double dd = (k2_(i) - k1_(i)) / sc;
      d2 += dd * dd;
    }
    d2 = std::sqrt(d2 / n) / h0;
    const double dmax = std::max(d1, d2);
    const double h1 = dmax <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / dmax, 1.0 / 5.0);
    const double h = std::min(100.0 * h0, h1);
    return std::isfinite(h) && h > 0.0 ? h : h0;
  }

  Dopri5Settings settings_;
  X k1_, k2_, k3_, k4_, k5_, k6_, k7_, tmp_, x_new_;
  double h_next_ = 0.0;
};

}  // namespace hoclbf::math
