// Post-processing of an SCvx result (docs/scvx.md §5): dense single-shooting re-integration,
// constraint margins on the dense trajectory, the CSV and JSON texts (written to files by
// io::write_scvx_outputs).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hoclbf/math/integrators.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::scvx {

namespace {

using R = models::Rocket6DoF;

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  if (std::isinf(v)) {
    out += v > 0 ? "inf" : "-inf";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// JSON has no inf/nan: those become null.
void append_json_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  append_number(out, v);
}

void append_json_string(std::string& out, std::string_view s) {
  out += '"';
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

double gimbal_angle(const Eigen::Vector3d& T) {
  const double n = T.norm();
  return n > 0.0 ? std::acos(std::clamp(T(2) / n, -1.0, 1.0)) : 0.0;
}

double tilt_angle(const Eigen::Vector4d& q) {
  // cos θ = 1 − 2(q₁² + q₂²) for a unit quaternion (body z against inertial z).
  const double c = (q(0) * q(0) + q(3) * q(3) - q(1) * q(1) - q(2) * q(2)) / q.squaredNorm();
  return std::acos(std::clamp(c, -1.0, 1.0));
}

double glide_margin(const LandingProblem& p, const Eigen::Vector3d& r) {
  if (!(p.vehicle.glide_slope < std::numbers::pi / 2.0))
    return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d e = r - p.x_final.segment<3>(R::kPosition);
  return std::tan(p.vehicle.glide_slope) * (e(2) + models::glide_slope_apex_depth(p.vehicle)) -
         e.head<2>().norm();
}

void update(ConstraintMargin& m, double value, double t) {
  if (value < m.value) {
    m.value = value;
    m.time = t;
  }
}

}  // namespace

Trajectory node_trajectory(const Result& result) {
  Trajectory tr;
  const auto K = result.X.cols();
  tr.t.resize(K);
  tr.node.resize(K);
  for (Eigen::Index k = 0; k < K; ++k) {
    tr.t(k) = result.sigma * static_cast<double>(k) / static_cast<double>(K - 1);
    tr.node(k) = static_cast<int>(k);
  }
  tr.x = result.X;
  tr.u = result.U;
  return tr;
}

Trajectory reintegrate(const LandingProblem& problem, const Result& result,
                       int samples_per_interval, double rtol, double atol) {
  if (samples_per_interval < 1)
    throw std::invalid_argument(
        "reintegrate: samples_per_interval = " + std::to_string(samples_per_interval) + " < 1");
  const auto K = static_cast<int>(result.X.cols());
  if (K < 2 || result.U.cols() != K || !(result.sigma > 0.0))
    throw std::invalid_argument("reintegrate: the result holds no trajectory (status " +
                                std::string(to_string(result.status)) + ")");
  const R model(problem.vehicle);
  const int S = samples_per_interval;
  const int N = (K - 1) * S + 1;
  Trajectory tr;
  tr.t.resize(N);
  tr.x.resize(kNx, N);
  tr.u.resize(kNu, N);
  tr.node = Eigen::VectorXi::Constant(N, -1);
  const double sigma = result.sigma;
  const double dtau = 1.0 / static_cast<double>(K - 1);
  math::Dopri5Settings ds;
  ds.rtol = rtol;
  ds.atol = atol;
  ds.h_max = dtau / 2.0;
  math::Dopri5<StateVector> ode(kNx, ds);
  StateVector x = problem.x_initial;
  tr.t(0) = 0.0;
  tr.x.col(0) = x;
  tr.u.col(0) = result.U.col(0);
  tr.node(0) = 0;
  for (int k = 0; k + 1 < K; ++k) {
    const double tau_k = static_cast<double>(k) * dtau;
    const InputVector u_k = result.U.col(k);
    const InputVector u_kp1 = result.U.col(k + 1);
    // First-order hold: (τ_{k+1} − τ)/Δτ on the current input, (τ − τ_k)/Δτ on the next.
    auto rhs = [&](double tau, const StateVector& xs, StateVector& dx) {
      const double lp = std::clamp((tau - tau_k) / dtau, 0.0, 1.0);
      const InputVector u = (1.0 - lp) * u_k + lp * u_kp1;
      model.dynamics(xs, u, dx);
      dx *= sigma;
    };
    for (int j = 1; j <= S; ++j) {
      const double a = tau_k + dtau * static_cast<double>(j - 1) / S;
      const double b = j == S ? static_cast<double>(k + 1) * dtau : tau_k + dtau * j / S;
      const auto r = ode.integrate(rhs, a, b, x);
      const int idx = k * S + j;
      if (r.status != math::IntegratorStatus::Success) x.setConstant(std::nan(""));
      const double lp = static_cast<double>(j) / S;
      tr.t(idx) = sigma * b;
      tr.x.col(idx) = x;
      tr.u.col(idx) = (1.0 - lp) * u_k + lp * u_kp1;
      if (j == S) tr.node(idx) = k + 1;
    }
  }
  return tr;
}

double ConstraintReport::worst() const noexcept {
  return std::min({mass.value, glide_slope.value, rate.value, thrust_max.value, thrust_min.value,
                   gimbal.value, roll_torque.value, tilt.value});
}

ConstraintReport check_constraints(const LandingProblem& p, const Trajectory& tr) {
  ConstraintReport rep;
  const auto& v = p.vehicle;
  const bool tilt = p.tilt_max < std::numbers::pi / 2.0;
  bool r_final_fixed = true;
  for (int i = 0; i < 3; ++i)
    r_final_fixed &= p.final_fixed[static_cast<std::size_t>(R::kPosition + i)];
  for (Eigen::Index i = 0; i < tr.t.size(); ++i) {
    const double t = tr.t(i);
    const auto x = tr.x.col(i);
    const Eigen::Vector3d T = tr.u.col(i).segment<3>(R::kThrust);
    update(rep.mass, x(R::kMass) - v.m_dry, t);
    // At an imposed landing site the last sample is the apex itself (margin 0 ± defect):
    // it is checked by terminal_error, not here.
    if (!(r_final_fixed && i + 1 == tr.t.size()))
      update(rep.glide_slope, glide_margin(p, x.segment<3>(R::kPosition)), t);
    update(rep.rate, v.omega_max - x.segment<3>(R::kRate).norm(), t);
    update(rep.thrust_max, v.T_max - T.norm(), t);
    update(rep.thrust_min, T.norm() - v.T_min, t);
    update(rep.gimbal, T(2) - std::cos(v.gimbal_max) * T.norm(), t);
    update(rep.roll_torque, v.roll_torque_max - std::abs(tr.u(R::kRollTorque, i)), t);
    if (tilt)
      update(rep.tilt, std::cos(tilt_angle(x.segment<4>(R::kAttitude))) - std::cos(p.tilt_max), t);
  }
  return rep;
}

TerminalError terminal_error(const LandingProblem& p, const Trajectory& tr) {
  return terminal_error(p, StateVector(tr.x.col(tr.x.cols() - 1)));
}

TerminalError terminal_error(const LandingProblem& p, const StateVector& x) {
  TerminalError e;
  auto err = [&](int offset, int size) {
    double s = 0.0;
    for (int i = offset; i < offset + size; ++i)
      if (p.final_fixed[static_cast<std::size_t>(i)] &&
          !(p.final_yaw_free && (i == R::kAttitude || i == R::kAttitude + 3)))
        s += std::pow(x(i) - p.x_final(i), 2);
    return std::sqrt(s);
  };
  e.position = err(R::kPosition, 3);
  e.velocity = err(R::kVelocity, 3);
  e.attitude = err(R::kAttitude, 4);
  e.rate = err(R::kRate, 3);
  return e;
}

std::vector<std::string> trajectory_csv_columns() {
  return {"t",          "x.m",         "x.r_x",      "x.r_y",    "x.r_z",        "x.v_x",
          "x.v_y",      "x.v_z",       "x.q_0",      "x.q_1",    "x.q_2",        "x.q_3",
          "x.w_x",      "x.w_y",       "x.w_z",      "u.T_x",    "u.T_y",        "u.T_z",
          "u.tau_roll", "thrust_norm", "gimbal_deg", "tilt_deg", "glide_margin", "node"};
}

std::string trajectory_csv(const Trajectory& tr, const LandingProblem& p) {
  std::string out;
  const auto cols = trajectory_csv_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) out += ',';
    out += cols[i];
  }
  out += '\n';
  out.reserve(out.size() + static_cast<std::size_t>(tr.t.size()) * cols.size() * 14);
  for (Eigen::Index i = 0; i < tr.t.size(); ++i) {
    append_number(out, tr.t(i));
    for (int j = 0; j < kNx; ++j) {
      out += ',';
      append_number(out, tr.x(j, i));
    }
    for (int j = 0; j < kNu; ++j) {
      out += ',';
      append_number(out, tr.u(j, i));
    }
    const Eigen::Vector3d T = tr.u.col(i).segment<3>(R::kThrust);
    out += ',';
    append_number(out, T.norm());
    out += ',';
    append_number(out, gimbal_angle(T) * kRadToDeg);
    out += ',';
    append_number(out, tilt_angle(tr.x.col(i).segment<4>(R::kAttitude)) * kRadToDeg);
    out += ',';
    append_number(out, glide_margin(p, tr.x.col(i).segment<3>(R::kPosition)));
    out += ',';
    out += std::to_string(tr.node.size() == tr.t.size() ? tr.node(i) : -1);
    out += '\n';
  }
  return out;
}

std::string summary_json(const LandingProblem& p, const Settings& s, const Result& r,
                         const Trajectory& dense) {
  std::string o;
  auto key = [&](std::string_view k, int indent = 2) {
    o.append(static_cast<std::size_t>(indent), ' ');
    append_json_string(o, k);
    o += ": ";
  };
  auto number = [&](std::string_view k, double v, bool last = false, int indent = 2) {
    key(k, indent);
    append_json_number(o, v);
    o += last ? "\n" : ",\n";
  };
  auto text = [&](std::string_view k, std::string_view v, bool last = false, int indent = 2) {
    key(k, indent);
    append_json_string(o, v);
    o += last ? "\n" : ",\n";
  };
  const double m0 = p.x_initial(R::kMass);
  const bool have = r.X.cols() >= 2;
  const double m_f = have ? r.final_mass() : std::nan("");
  o += "{\n";
  text("problem", p.name);
  text("status", to_string(r.status));
  text("objective", s.objective == Objective::MinimumTime ? "minimum_time" : "minimum_fuel");
  number("iterations", r.iterations);
  number("t_f", r.sigma);
  number("final_mass", m_f);
  number("fuel", m0 - m_f);
  number("nu_norm1", r.nu_norm1);
  number("trust_region_sum", r.trust_sum);
  number("defect", r.defect);
  number("rejected_steps", r.rejected_steps);
  text("last_socp_status", conic::to_string(r.last_socp_status));
  if (dense.t.size() > 0) {
    const TerminalError te = terminal_error(p, dense);
    const ConstraintReport cr = check_constraints(p, dense);
    key("reintegration");
    o += "{\n";
    number("samples", static_cast<double>(dense.t.size()), false, 4);
    number("position_error", te.position, false, 4);
    number("velocity_error", te.velocity, false, 4);
    number("attitude_error", te.attitude, false, 4);
    number("rate_error", te.rate, true, 4);
    o += "  },\n";
    key("constraint_margins");
    o += "{\n";
    number("mass", cr.mass.value, false, 4);
    number("glide_slope", cr.glide_slope.value, false, 4);
    number("angular_rate", cr.rate.value, false, 4);
    number("thrust_max", cr.thrust_max.value, false, 4);
    number("thrust_min", cr.thrust_min.value, false, 4);
    number("gimbal", cr.gimbal.value, false, 4);
    number("roll_torque", cr.roll_torque.value, false, 4);
    number("tilt", cr.tilt.value, true, 4);
    o += "  },\n";
  }
  // The solver's continuous-time check of the returned iterate (docs/scvx.md §3.3): largest
  // violation per path constraint between the nodes, and the re-integration miss.
  number("path_rounds", r.path_rounds);
  number("polish_iterations", r.polish_iterations);
  if (r.path_check.finite) {
    const PathCheck& c = r.path_check;
    key("path_check");
    o += "{\n";
    number("mass", c.mass, false, 4);
    number("glide_slope", c.glide_slope, false, 4);
    number("angular_rate", c.rate, false, 4);
    number("thrust_max", c.thrust_max, false, 4);
    number("thrust_min", c.thrust_min, false, 4);
    number("gimbal", c.gimbal, false, 4);
    number("roll_torque", c.roll_torque, false, 4);
    number("tilt", c.tilt, false, 4);
    number("position_miss", c.terminal.position, false, 4);
    number("velocity_miss", c.terminal.velocity, true, 4);
    o += "  },\n";
  }
  if (dense.t.size() > 0) {
    // The same violations on the written dense trajectory (its samples only).
    const ConstraintReport cr = check_constraints(p, dense);
    key("dense_violations");
    o += "{\n";
    const auto viol = [](const ConstraintMargin& m) { return std::max(0.0, -m.value); };
    number("mass", viol(cr.mass), false, 4);
    number("glide_slope", viol(cr.glide_slope), false, 4);
    number("angular_rate", viol(cr.rate), false, 4);
    number("thrust_max", viol(cr.thrust_max), false, 4);
    number("thrust_min", viol(cr.thrust_min), false, 4);
    number("gimbal", viol(cr.gimbal), false, 4);
    number("roll_torque", viol(cr.roll_torque), false, 4);
    number("tilt", viol(cr.tilt), true, 4);
    o += "  },\n";
  }
  key("time_s");
  o += "{\n";
  number("setup", r.setup_time_s, false, 4);
  number("total", r.total_time_s, false, 4);
  number("discretisation", r.discretisation_time_s, false, 4);
  number("socp", r.socp_time_s, true, 4);
  o += "  },\n";
  key("history");
  o += "[\n";
  for (std::size_t i = 0; i < r.history.size(); ++i) {
    const IterationInfo& h = r.history[i];
    o += "    {";
    const auto f = [&](std::string_view k, double v, bool last = false) {
      append_json_string(o, k);
      o += ": ";
      append_json_number(o, v);
      if (!last) o += ", ";
    };
    f("iteration", h.iteration);
    f("cost", h.cost);
    f("nu_norm1", h.nu_norm1);
    f("trust_region_sum", h.trust_sum);
    f("sigma", h.sigma);
    f("defect", h.defect);
    f("socp_iterations", h.socp_iterations);
    f("socp_time_s", h.socp_time_s);
    f("discretisation_time_s", h.discretisation_time_s);
    f("trust_radius", h.trust_radius);
    f("rho", h.rho);
    f("predicted_decrease", h.predicted_decrease);
    f("actual_decrease", h.actual_decrease);
    f("penalty_weight", h.penalty_weight);
    f("multiplier_norm", h.multiplier_norm);
    o += "\"multipliers_updated\": ";
    o += h.multipliers_updated ? "true, " : "false, ";
    o += "\"accepted\": ";
    o += h.accepted ? "true, " : "false, ";
    o += "\"socp_status\": ";
    append_json_string(o, conic::to_string(h.socp_status));
    o += i + 1 < r.history.size() ? "},\n" : "}\n";
  }
  o += "  ],\n";
  key("settings");
  o += "{\n";
  number("K", s.K, false, 4);
  number("w_time", s.w_time, false, 4);
  number("w_fuel", s.w_fuel, false, 4);
  number("w_virtual", s.w_virtual, false, 4);
  number("w_trust", s.w_trust, false, 4);
  number("w_trust_sigma", s.w_trust_sigma, false, 4);
  number("w_roll_torque", s.w_roll_torque, false, 4);
  number("nu_tol", s.nu_tol, false, 4);
  number("delta_tol", s.delta_tol, false, 4);
  text("trust_region", to_string(s.trust_region), false, 4);
  number("rho0", s.rho0, false, 4);
  number("rho1", s.rho1, false, 4);
  number("rho2", s.rho2, false, 4);
  number("tr_shrink", s.tr_shrink, false, 4);
  number("tr_grow", s.tr_grow, false, 4);
  number("tr_radius0", s.tr_radius0, false, 4);
  number("tr_radius_min", s.tr_radius_min, false, 4);
  number("tr_radius_max", s.tr_radius_max, false, 4);
  number("cost_tol", s.cost_tol, false, 4);
  number("al_w0", s.al_w0, false, 4);
  number("al_beta", s.al_beta, false, 4);
  number("al_w_max", s.al_w_max, false, 4);
  number("al_gamma", s.al_gamma, false, 4);
  number("opt_tol", s.opt_tol, false, 4);
  number("feas_tol", s.feas_tol, false, 4);
  o += "    \"continuous_time\": ";
  o += s.continuous_time ? "true,\n" : "false,\n";
  number("polish_feas_tol", s.polish_feas_tol, false, 4);
  number("path_tol", s.path_tol, false, 4);
  number("terminal_tol", s.terminal_tol, false, 4);
  number("path_margin", s.path_margin, false, 4);
  number("max_path_rounds", s.max_path_rounds, false, 4);
  number("max_polish_iterations", s.max_polish_iterations, false, 4);
  number("path_check_samples", s.path_check_samples, false, 4);
  number("max_iterations", s.max_iterations, false, 4);
  number("rk4_substeps", s.rk4_substeps, false, 4);
  text("final_yaw", p.final_yaw_free ? "free" : "fixed", false, 4);
  text("final_lateral_thrust", p.final_lateral_thrust_zero ? "zero" : "free", false, 4);
  number("t_f_guess", p.t_f_guess, true, 4);
  o += "  }\n";
  o += "}\n";
  return o;
}

}  // namespace hoclbf::scvx
