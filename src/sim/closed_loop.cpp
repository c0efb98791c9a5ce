// The closed loop of docs/method.md §6 (Algorithm 1); behaviour documented in
// docs/simulation.md.
#include "hoclbf/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <new>

#include "hoclbf/math/format.hpp"

namespace hoclbf::sim {

std::string_view to_string(Integrator integrator) noexcept {
  return integrator == Integrator::Rk4 ? "rk4" : "dopri5";
}

std::string_view to_string(FailurePolicy policy) noexcept {
  switch (policy) {
    case FailurePolicy::Stop:
      return "stop";
    case FailurePolicy::HoldLastInput:
      return "hold_last_input";
    case FailurePolicy::ZeroInput:
      return "zero_input";
    case FailurePolicy::FallbackInput:
      return "fallback_input";
  }
  return "unknown";
}

std::string_view to_string(PolicyAction action) noexcept {
  switch (action) {
    case PolicyAction::None:
      return "none";
    case PolicyAction::Stop:
      return "stop";
    case PolicyAction::HoldLastInput:
      return "hold_last_input";
    case PolicyAction::ZeroInput:
      return "zero_input";
    case PolicyAction::FallbackInput:
      return "fallback_input";
    case PolicyAction::LawFallback:
      return "law_fallback";
  }
  return "unknown";
}

StepTimeStats step_time_stats(const Eigen::VectorXd& step_us, Eigen::Index rows) {
  StepTimeStats s;
  rows = std::min(rows, step_us.size());
  if (rows <= 0) return s;
  std::vector<double> v(step_us.data(), step_us.data() + rows);
  std::sort(v.begin(), v.end());
  const auto n = v.size();
  s.median_us = n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  // Nearest-rank percentile: the smallest value with at least 99 % of the samples ≤ it.
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n)));
  s.p99_us = v[std::max<std::size_t>(rank, 1) - 1];
  s.max_us = v.back();
  return s;
}

namespace {
enum class EndKind : std::uint8_t {
  None,
  Converged,
  TimeLimit,
  PolicyStop,
  NonFiniteState,
  IntegratorFailed,
  Event,
  LogOutOfMemory
};
}  // namespace

struct ClosedLoop::Impl {
  LoopParts parts;
  Plant* plant = nullptr;
  ControlLaw* law = nullptr;
  SignalLayout layout;
  LoopSettings s;
  Eigen::Index n = 0, m = 0, nh = 0, ne = 0;
  Eigen::Index max_steps = 0;  // min(ceil(t_max/dt), kMaxControlSteps)
  bool step_limited = false;   // ceil(t_max/dt) > kMaxControlSteps
  Eigen::Index k = 0;
  double t = 0.0;

  Eigen::VectorXd x, x_est, d_dist, no_dist, u_cmd, u_applied, u_last, fallback, zero_input;
  Eigen::VectorXd h, h_sub, g, g_prev, x_prev_sub, f_a, f_b, x_interp, target, weights;
  std::vector<char> event_active;
  bool have_last = false;
  StepReport report;

  math::Dopri5<Eigen::VectorXd> dopri5{1};
  math::Rk4<Eigen::VectorXd> rk4{1};

  RunLog log;
  std::vector<Extreme> worst_steps, worst_sub;
  long substeps = 0;

  bool done = false;
  EndKind end = EndKind::None;
  StepStatus fail_status = StepStatus::Ok;
  std::string_view fail_message;
  math::IntegratorStatus integrator_status = math::IntegratorStatus::Success;
  double end_time = 0.0;
  int event = -1;

  // The first failed step, its message copied into a fixed buffer (the law's text is valid
  // only until its next step).
  double ff_time = std::numeric_limits<double>::quiet_NaN();
  StepStatus ff_status = StepStatus::Ok;
  int ff_level = 0;
  std::array<char, 2048> ff_message{};
  std::size_t ff_length = 0;

  // Sub-step bookkeeping for event location.
  double t_prev_sub = 0.0;
  bool event_fired = false;

  bool has_target = false;  // some stop weight > 0

  // sqrt(Σ wᵢ(x_f,i − xᵢ)²); NaN when no state is weighted (no target to be far from).
  double distance(const Eigen::VectorXd& xs) const noexcept {
    if (!has_target) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double e = target(i) - xs(i);
      sum += weights(i) * e * e;
    }
    return std::sqrt(sum);
  }

  void finish(EndKind kind) noexcept {
    done = true;
    end = kind;
    end_time = t;
  }

  static void note(Extreme& e, double value, double time) noexcept {
    // NaN compares false, so a NaN h is caught by the second test.
    if (value < e.value || (std::isnan(value) && !std::isnan(e.value))) {
      e.value = value;
      e.time = time;
    }
  }

  // ẋ of the true plant, with the disturbance (if any) at (ts, xs).
  void rhs(double ts, const Eigen::VectorXd& xs, Eigen::VectorXd& dx) noexcept {
    if (parts.disturbance != nullptr) {
      parts.disturbance->evaluate(ts, xs, d_dist);
      plant->dynamics(ts, xs, u_applied, d_dist, dx);
    } else {
      plant->dynamics(ts, xs, u_applied, no_dist, dx);
    }
  }

  // Cubic Hermite interpolant of the sub-step [t_a, t_b] at fraction s (x_prev_sub, f_a at
  // t_a; xs, f_b at t_b) into x_interp: 4th-order accurate, enough to place an event inside
  // an accepted step of a 5th-order method.
  void hermite(const Eigen::VectorXd& xs, double span, double s_frac) noexcept {
    const double s2 = s_frac * s_frac, s3 = s2 * s_frac;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s_frac;
    const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    x_interp = h00 * x_prev_sub + (h10 * span) * f_a + h01 * xs + (h11 * span) * f_b;
  }

  // Locates the crossing of event j inside the sub-step ending at (ts, xs) by the Illinois
  // (modified regula falsi) method on the Hermite interpolant; leaves x = event state.
  void locate_event(Eigen::Index j, double ts, const Eigen::VectorXd& xs) noexcept {
    const double span = ts - t_prev_sub;
    rhs(t_prev_sub, x_prev_sub, f_a);
    rhs(ts, xs, f_b);
    double lo = 0.0, hi = 1.0, g_lo = g_prev(j), g_hi = g(j);
    int side = 0;
    double s_frac = 1.0;
    for (int it = 0; it < 60 && hi - lo > 1e-13; ++it) {
      s_frac = (g_hi - g_lo) != 0.0 ? lo + (hi - lo) * g_lo / (g_lo - g_hi) : 0.5 * (lo + hi);
      if (!(s_frac > lo && s_frac < hi)) s_frac = 0.5 * (lo + hi);
      hermite(xs, span, s_frac);
      parts.events->evaluate(t_prev_sub + s_frac * span, x_interp, g);
      const double gv = g(j);
      if (gv > 0.0) {
        lo = s_frac;
        g_lo = gv;
        if (side == -1) g_hi *= 0.5;
        side = -1;
      } else {
        hi = s_frac;
        g_hi = gv;
        if (side == 1) g_lo *= 0.5;
        side = 1;
        if (gv == 0.0) break;
      }
    }
    // The event state is the first point at or past the crossing (g ≤ 0).
    hermite(xs, span, hi);
    x = x_interp;
    t = t_prev_sub + hi * span;
  }

  // Observer of accepted sub-steps; returning false stops the integrator.
  bool on_substep(double ts, const Eigen::VectorXd& xs) noexcept {
    ++substeps;
    if (ne > 0) {
      parts.events->evaluate(ts, xs, g);
      for (Eigen::Index j = 0; j < ne; ++j) {
        if (event_active[static_cast<std::size_t>(j)] && g_prev(j) > 0.0 && !(g(j) > 0.0)) {
          locate_event(j, ts, xs);
          event = static_cast<int>(j);
          event_fired = true;
          law->safety(t, x, h_sub);
          for (Eigen::Index i = 0; i < nh; ++i)
            note(worst_sub[static_cast<std::size_t>(i)], h_sub(i), t);
          return false;
        }
      }
      g_prev = g;
    }
    law->safety(ts, xs, h_sub);
    for (Eigen::Index i = 0; i < nh; ++i)
      note(worst_sub[static_cast<std::size_t>(i)], h_sub(i), ts);
    x_prev_sub = xs;
    t_prev_sub = ts;
    return true;
  }

  // Doubles the log's capacity (at most max_steps), the new columns NaN. False when the
  // memory is not there; the log is then as it was up to its rows.
  bool grow_log() noexcept {
    const Eigen::Index old_cap = log.capacity();
    const Eigen::Index cap = std::min(max_steps, std::max<Eigen::Index>(2 * old_cap, 1));
    const Eigen::Index extra = cap - old_cap;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto grow_vector = [&](Eigen::VectorXd& v) {
      v.conservativeResize(cap);
      v.tail(extra).setConstant(nan);
    };
    const auto grow_matrix = [&](Eigen::MatrixXd& M) {
      M.conservativeResize(Eigen::NoChange, cap);
      M.rightCols(extra).setConstant(nan);
    };
    try {
      grow_vector(log.time);
      grow_matrix(log.state);
      grow_matrix(log.input);
      grow_matrix(log.clf);
      grow_matrix(log.cbf);
      grow_matrix(log.delta);
      grow_matrix(log.rate);
      grow_matrix(log.class_k);
      log.status.resize(static_cast<std::size_t>(cap), StepStatus::Ok);
      log.action.resize(static_cast<std::size_t>(cap), PolicyAction::None);
      log.iterations.resize(static_cast<std::size_t>(cap), 0);
      grow_vector(log.step_us);
      grow_vector(log.distance);
      log.fallback.resize(static_cast<std::size_t>(cap), 0);
      grow_vector(log.slack);
    } catch (const std::bad_alloc&) {
      return false;
    }
    return true;
  }

  // Appends row log.rows; false (nothing recorded) when the log cannot grow.
  bool record(const Eigen::VectorXd& u, double step_us, PolicyAction action) noexcept {
    const Eigen::Index r = log.rows;
    if (r >= log.capacity() && !grow_log()) return false;
    log.time(r) = t;
    log.state.col(r) = x;
    log.input.col(r) = u;
    log.clf.col(r) = report.clf;
    log.cbf.col(r) = h;
    log.delta.col(r) = report.delta;
    log.rate.col(r) = report.rate;
    log.class_k.col(r) = report.class_k;
    log.status[static_cast<std::size_t>(r)] = report.status;
    log.action[static_cast<std::size_t>(r)] = action;
    log.iterations[static_cast<std::size_t>(r)] = report.solver_iterations;
    log.step_us(r) = step_us;
    log.distance(r) = distance(x);
    log.fallback[static_cast<std::size_t>(r)] = report.fallback_level;
    log.slack(r) = report.slack;
    log.rows = r + 1;
    return true;
  }

  bool record_or_finish(const Eigen::VectorXd& u, double step_us, PolicyAction action) noexcept {
    if (record(u, step_us, action)) return true;
    finish(EndKind::LogOutOfMemory);
    return false;
  }

  bool step() noexcept {
    if (done) return false;
    if (!x.allFinite()) {
      finish(EndKind::NonFiniteState);
      return false;
    }
    if (s.stop_epsilon > 0.0 && distance(x) < s.stop_epsilon) {
      finish(EndKind::Converged);
      return false;
    }
    if (k >= max_steps) {
      finish(EndKind::TimeLimit);
      return false;
    }

    // Safety functions at the control step (independent of the controller's success).
    law->safety(t, x, h);
    for (Eigen::Index i = 0; i < nh; ++i) note(worst_steps[static_cast<std::size_t>(i)], h(i), t);

    report.status = StepStatus::Ok;
    report.message = {};
    report.solver_iterations = 0;
    report.fallback_level = 0;
    report.slack = 0.0;
    // The law's work beside the step (ControlLaw::prepare, e.g. a planner) is not timed
    // as part of the step.
    if (parts.sensing != nullptr) parts.sensing->measure(t, x, x_est);
    const Eigen::VectorXd& x_law = parts.sensing != nullptr ? x_est : x;
    law->prepare(t, x_law);
    const auto t0 = std::chrono::steady_clock::now();
    law->control(t, x_law, u_cmd, report);
    const auto t1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    if (is_ok(report.status) && !u_cmd.allFinite()) {
      report.status = StepStatus::InvalidInput;
      report.message = "controller returned a non-finite input";
    }
    // A law fallback counts only with a finite input; otherwise the failure policy acts.
    if (is_ok(report.status) || !u_cmd.allFinite()) report.fallback_level = 0;
    if (!is_ok(report.status) && std::isnan(ff_time)) {
      ff_time = t;
      ff_status = report.status;
      ff_level = report.fallback_level;
      const std::string_view msg = report.message.empty() ? law->latest_message() : report.message;
      ff_length = std::min(msg.size(), ff_message.size() - 1);
      std::copy_n(msg.data(), ff_length, ff_message.data());
    }

    PolicyAction action = PolicyAction::None;
    if (is_ok(report.status)) {
      u_applied = u_cmd;
    } else if (report.fallback_level > 0) {
      action = PolicyAction::LawFallback;
      u_applied = u_cmd;
    } else {
      switch (s.failure_policy) {
        case FailurePolicy::Stop:
          action = PolicyAction::Stop;
          break;
        case FailurePolicy::HoldLastInput:
          action = PolicyAction::HoldLastInput;
          u_applied = have_last ? u_last : fallback;
          break;
        case FailurePolicy::ZeroInput:
          action = PolicyAction::ZeroInput;
          u_applied = zero_input;
          break;
        case FailurePolicy::FallbackInput:
          action = PolicyAction::FallbackInput;
          u_applied = fallback;
          break;
      }
    }
    if (action == PolicyAction::Stop) {
      // The failed row is logged with the input that would have been held: never NaN.
      if (!record_or_finish(have_last ? u_last : zero_input, us, action)) return false;
      fail_status = report.status;
      fail_message = report.message;
      finish(EndKind::PolicyStop);
      return false;
    }
    if (!record_or_finish(u_applied, us, action)) return false;
    u_last = u_applied;
    have_last = true;

    // Zero-order hold propagation over [t_k, t_k + dt].
    const double t_next = static_cast<double>(k + 1) * s.dt;
    x_prev_sub = x;
    t_prev_sub = t;
    if (ne > 0) parts.events->evaluate(t, x, g_prev);
    event_fired = false;
    auto rhs = [this](double ts, const Eigen::VectorXd& xs, Eigen::VectorXd& dx) {
      this->rhs(ts, xs, dx);
    };
    auto observer = [this](double ts, const Eigen::VectorXd& xs) { return on_substep(ts, xs); };
    math::IntegrationResult r;
    if (s.integrator == Integrator::Dopri5) {
      r = dopri5.integrate(rhs, t, t_next, x, observer);
    } else {
      r = rk4.integrate(rhs, t, t_next, x, s.dt / s.rk4_substeps, observer);
    }
    ++k;
    if (event_fired) {
      finish(EndKind::Event);
      return false;
    }
    if (r.status != math::IntegratorStatus::Success) {
      integrator_status = r.status;
      t = r.t;
      finish(EndKind::IntegratorFailed);
      return false;
    }
    t = t_next;
    plant->project_state(x);
    return true;
  }
};

ClosedLoop::ClosedLoop() : impl_(std::make_unique<Impl>()) {}
ClosedLoop::~ClosedLoop() = default;
ClosedLoop::ClosedLoop(ClosedLoop&&) noexcept = default;
ClosedLoop& ClosedLoop::operator=(ClosedLoop&&) noexcept = default;

namespace {
[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

std::string num(double v) {
  return math::format_number(v);
}
}  // namespace

void ClosedLoop::setup(const LoopParts& parts, const LoopSettings& settings,
                       const Eigen::VectorXd& x0) {
  Impl& d = *impl_;
  if (parts.plant == nullptr) bad("closed loop: no plant");
  if (parts.law == nullptr) bad("closed loop: no control law");
  SignalLayout L;
  {
    const PlantLayout& P = parts.plant->layout();
    const LawLayout& C = parts.law->layout();
    L.state = P.state;
    L.state_groups = P.state_groups;
    L.input = P.input;
    L.disturbance = P.disturbance;
    L.clf = C.clf;
    L.delta = C.clf;
    L.rate = C.clf;
    L.cbf = C.cbf;
    L.class_k = C.class_k;
    if (parts.events != nullptr) L.events = parts.events->names();
  }
  const auto n = static_cast<Eigen::Index>(L.state.size());
  const auto m = static_cast<Eigen::Index>(L.input.size());
  const auto nh = static_cast<Eigen::Index>(L.cbf.size());
  const auto ne = static_cast<Eigen::Index>(L.events.size());
  if (n == 0) bad("layout: the system has no state");
  if (!(settings.dt > 0.0) || !std::isfinite(settings.dt))
    bad("simulation.dt must be > 0, got " + num(settings.dt));
  if (!(settings.t_max > 0.0) || !std::isfinite(settings.t_max))
    bad("simulation.t_max must be > 0, got " + num(settings.t_max));
  if (settings.rk4_substeps < 1)
    bad("simulation.rk4_substeps must be >= 1, got " + std::to_string(settings.rk4_substeps));
  if (!(settings.dopri5.rtol > 0.0) || !(settings.dopri5.atol > 0.0))
    bad("simulation.rtol and simulation.atol must be > 0, got " + num(settings.dopri5.rtol) +
        " and " + num(settings.dopri5.atol));
  if (parts.law->state_dim() >= 0 && parts.law->state_dim() != n)
    bad("control law expects a state of " + std::to_string(parts.law->state_dim()) +
        " entries, the plant has " + std::to_string(n));
  if (parts.law->input_dim() >= 0 && parts.law->input_dim() != m)
    bad("control law produces " + std::to_string(parts.law->input_dim()) +
        " inputs, the plant takes " + std::to_string(m));
  if (x0.size() != n)
    bad("initial state has " + std::to_string(x0.size()) + " entries, the model has " +
        std::to_string(n));
  for (Eigen::Index i = 0; i < n; ++i)
    if (!std::isfinite(x0(i)))
      bad("initial state " + L.state[static_cast<std::size_t>(i)] +
          " is not finite: " + num(x0(i)));
  if (settings.target.size() != 0 && settings.target.size() != n)
    bad("target has " + std::to_string(settings.target.size()) + " entries, the model has " +
        std::to_string(n));
  if (settings.stop_weights.size() != 0 && settings.stop_weights.size() != n)
    bad("stop weights have " + std::to_string(settings.stop_weights.size()) +
        " entries, the model has " + std::to_string(n));
  for (Eigen::Index i = 0; i < settings.stop_weights.size(); ++i)
    if (!(settings.stop_weights(i) >= 0.0) || !std::isfinite(settings.stop_weights(i)))
      bad("stop weight of " + L.state[static_cast<std::size_t>(i)] + " must be >= 0, got " +
          num(settings.stop_weights(i)));
  if (settings.fallback_input.size() != 0 && settings.fallback_input.size() != m)
    bad("fallback_input has " + std::to_string(settings.fallback_input.size()) +
        " entries, the model has " + std::to_string(m) + " inputs");
  for (Eigen::Index i = 0; i < settings.fallback_input.size(); ++i)
    if (!std::isfinite(settings.fallback_input(i)))
      bad("fallback_input[" + std::to_string(i) +
          "] is not finite: " + num(settings.fallback_input(i)));
  if (settings.stop_epsilon > 0.0 && settings.stop_weights.size() != 0 &&
      !(settings.stop_weights.array() > 0.0).any())
    bad("stop_epsilon is " + num(settings.stop_epsilon) +
        " but every stop weight is 0: no state is checked");
  for (int e : settings.stop_events)
    if (e < 0 || e >= ne) bad("stop event index " + std::to_string(e) + " is out of range");

  d = Impl{};
  d.parts = parts;
  d.plant = parts.plant;
  d.law = parts.law;
  d.s = settings;
  d.n = n;
  d.m = m;
  d.nh = nh;
  d.ne = ne;
  d.target = settings.target.size() ? settings.target : Eigen::VectorXd::Zero(n);
  d.weights = settings.stop_weights.size() ? settings.stop_weights : Eigen::VectorXd::Ones(n);
  d.has_target = (d.weights.array() > 0.0).any();
  d.zero_input = Eigen::VectorXd::Zero(m);
  d.fallback = settings.fallback_input.size() ? settings.fallback_input : d.zero_input;
  d.x = x0;
  d.x_est = x0;
  d.d_dist = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(L.disturbance.size()));
  d.u_cmd = d.zero_input;
  d.u_applied = d.zero_input;
  d.u_last = d.zero_input;
  d.h = Eigen::VectorXd::Zero(nh);
  d.h_sub = Eigen::VectorXd::Zero(nh);
  d.g = Eigen::VectorXd::Zero(ne);
  d.g_prev = Eigen::VectorXd::Zero(ne);
  d.x_prev_sub = x0;
  d.f_a = Eigen::VectorXd::Zero(n);
  d.f_b = Eigen::VectorXd::Zero(n);
  d.x_interp = Eigen::VectorXd::Zero(n);
  d.event_active.assign(static_cast<std::size_t>(ne), settings.stop_on_all_events ? 1 : 0);
  for (int e : settings.stop_events) d.event_active[static_cast<std::size_t>(e)] = 1;
  d.report.resize(L);
  d.dopri5 = math::Dopri5<Eigen::VectorXd>(n, settings.dopri5);
  d.rk4 = math::Rk4<Eigen::VectorXd>(n);

  // ceil(t_max/dt) control steps (the allowance keeps 1.0/0.01 from becoming 101), at most
  // kMaxControlSteps: clamped as a double, so a ratio of 1e308/5e-324 (inf) is no undefined
  // cast.
  const double steps = std::ceil(settings.t_max / settings.dt * (1.0 - 1e-12));
  d.step_limited = !(steps <= kMaxControlSteps);
  d.max_steps = std::max<Eigen::Index>(
      1, static_cast<Eigen::Index>(d.step_limited ? kMaxControlSteps : steps));
  const Eigen::Index cap = std::min(d.max_steps, kReservedLogSteps);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RunLog& log = d.log;
  log.rows = 0;
  log.time = Eigen::VectorXd::Constant(cap, nan);
  log.state = Eigen::MatrixXd::Constant(n, cap, nan);
  log.input = Eigen::MatrixXd::Constant(m, cap, nan);
  log.clf = Eigen::MatrixXd::Constant(d.report.clf.size(), cap, nan);
  log.cbf = Eigen::MatrixXd::Constant(nh, cap, nan);
  log.delta = Eigen::MatrixXd::Constant(d.report.delta.size(), cap, nan);
  log.rate = Eigen::MatrixXd::Constant(d.report.rate.size(), cap, nan);
  log.class_k = Eigen::MatrixXd::Constant(d.report.class_k.size(), cap, nan);
  log.status.assign(static_cast<std::size_t>(cap), StepStatus::Ok);
  log.action.assign(static_cast<std::size_t>(cap), PolicyAction::None);
  log.iterations.assign(static_cast<std::size_t>(cap), 0);
  log.step_us = Eigen::VectorXd::Constant(cap, nan);
  log.distance = Eigen::VectorXd::Constant(cap, nan);
  log.fallback.assign(static_cast<std::size_t>(cap), 0);
  log.slack = Eigen::VectorXd::Constant(cap, nan);
  d.worst_steps.assign(static_cast<std::size_t>(nh), Extreme{});
  d.worst_sub.assign(static_cast<std::size_t>(nh), Extreme{});

  d.layout = std::move(L);
  d.law->reset(x0);
  if (parts.disturbance != nullptr) parts.disturbance->reset();
  if (parts.sensing != nullptr) parts.sensing->reset(x0);
  // The initial state counts as the first "sub-step" point of the continuous-time check.
  d.law->safety(0.0, x0, d.h_sub);
  for (Eigen::Index i = 0; i < nh; ++i)
    Impl::note(d.worst_sub[static_cast<std::size_t>(i)], d.h_sub(i), 0.0);
}

bool ClosedLoop::step() noexcept {
  return impl_->law != nullptr && impl_->step();
}

RunSummary ClosedLoop::run() {
  if (impl_->law == nullptr) throw std::logic_error("ClosedLoop::run() before setup()");
  while (step()) {
  }
  return summary();
}

bool ClosedLoop::finished() const noexcept {
  return impl_->done;
}
double ClosedLoop::time() const noexcept {
  return impl_->t;
}
const Eigen::VectorXd& ClosedLoop::state() const noexcept {
  return impl_->x;
}
const RunLog& ClosedLoop::log() const noexcept {
  return impl_->log;
}
const LoopSettings& ClosedLoop::settings() const noexcept {
  return impl_->s;
}
const SignalLayout& ClosedLoop::layout() const noexcept {
  return impl_->layout;
}
const LoopParts& ClosedLoop::parts() const noexcept {
  return impl_->parts;
}

RunSummary ClosedLoop::summary() const {
  const Impl& d = *impl_;
  if (d.law == nullptr) throw std::logic_error("ClosedLoop::summary() before setup()");
  const SignalLayout& L = d.layout;
  RunSummary out;
  out.final_time = d.t;
  out.final_state = d.x;
  out.final_error = d.distance(d.x);
  out.steps = d.log.rows;
  out.substeps = d.substeps;
  for (Eigen::Index i = 0; i < d.nh; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    out.safety.push_back({L.cbf[ui], d.worst_steps[ui], d.worst_sub[ui]});
  }
  for (Eigen::Index r = 0; r < d.log.rows; ++r) {
    ++out.status_counts[static_cast<std::size_t>(d.log.status[static_cast<std::size_t>(r)])];
    ++out.action_counts[static_cast<std::size_t>(d.log.action[static_cast<std::size_t>(r)])];
  }
  out.step_time = step_time_stats(d.log.step_us, d.log.rows);
  for (Eigen::Index r = 0; r < d.log.rows; ++r) {
    const int level = d.log.fallback[static_cast<std::size_t>(r)];
    if (level > 0) {
      ++out.fallback_steps;
      if (out.fallback_levels.size() < static_cast<std::size_t>(level))
        out.fallback_levels.resize(static_cast<std::size_t>(level), 0);
      ++out.fallback_levels[static_cast<std::size_t>(level - 1)];
    }
    if (d.log.slack(r) > out.max_slack) {
      out.max_slack = d.log.slack(r);
      out.max_slack_time = d.log.time(r);
    }
  }
  if (!std::isnan(d.ff_time)) {
    out.first_failure.time = d.ff_time;
    out.first_failure.status = d.ff_status;
    out.first_failure.fallback_level = d.ff_level;
    out.first_failure.message.assign(d.ff_message.data(), d.ff_length);
  }
  std::string unsafe;  // "; safety violated: name min … at t = …, …"
  for (const SafetyMargin& m : out.safety) {
    const Extreme& w = m.at_substeps.value < m.at_steps.value || std::isnan(m.at_substeps.value)
                           ? m.at_substeps
                           : m.at_steps;
    if (w.value >= 0.0) continue;
    out.violated.push_back(m.name);
    unsafe += (unsafe.empty() ? "; safety violated: " : ", ") + m.name + " min " + num(w.value) +
              " at t = " + num(w.time);
  }
  const std::string at = " at t = " + num(d.end_time);
  switch (d.end) {
    case EndKind::None:
      out.outcome = Outcome::Stopped;
      out.reason = "run not finished" + at;
      break;
    case EndKind::Converged:
      out.outcome = Outcome::Converged;
      out.reason = "distance to target " + num(out.final_error) + " < stop epsilon " +
                   num(d.s.stop_epsilon) + at;
      break;
    case EndKind::TimeLimit:
      out.outcome = Outcome::TimeLimit;
      out.reason = d.step_limited
                       ? "control-step limit " + std::to_string(d.max_steps) + " reached" + at +
                             " (t_max = " + math::format_number(d.s.t_max) + " would take " +
                             math::format_number(std::ceil(d.s.t_max / d.s.dt)) +
                             " steps of dt = " + math::format_number(d.s.dt) + ")"
                       : "time limit t_max = " + num(d.s.t_max) + " reached";
      break;
    case EndKind::PolicyStop:
      out.outcome = Outcome::Failed;
      out.reason = "control step " + std::string(to_string(d.fail_status)) + at +
                   (d.fail_message.empty() ? "" : " (" + std::string(d.fail_message) + ")") +
                   "; failure policy stop";
      break;
    case EndKind::NonFiniteState:
      out.outcome = Outcome::Failed;
      out.reason = "non-finite state" + at;
      break;
    case EndKind::LogOutOfMemory:
      out.outcome = Outcome::Failed;
      out.reason = "out of memory: the run log cannot grow past " + std::to_string(d.log.rows) +
                   " control steps" + at;
      break;
    case EndKind::IntegratorFailed:
      out.outcome = Outcome::Failed;
      out.reason = std::string("integrator: ") + math::to_string(d.integrator_status) + at;
      break;
    case EndKind::Event: {
      out.event = d.event;
      out.event_name = L.events[static_cast<std::size_t>(d.event)];
      EventVerdict v = d.parts.events->classify(d.event, d.t, d.x);
      out.outcome = v.outcome;
      out.reason = v.reason + at;
      break;
    }
  }
  // Reaching the goal through an unsafe state is not a success (docs/simulation.md §Outcomes).
  if (!out.violated.empty()) {
    if (out.outcome == Outcome::Landed) out.outcome = Outcome::LandedUnsafe;
    if (out.outcome == Outcome::Converged) out.outcome = Outcome::ConvergedUnsafe;
    out.reason += unsafe;
  }
  return out;
}

}  // namespace hoclbf::sim
