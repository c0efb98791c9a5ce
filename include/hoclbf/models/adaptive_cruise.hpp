// hoclbf::models::adaptive_cruise — adaptive cruise control (Ames, Grizzle, Tabuada, CDC 2014),
// a control-affine benchmark for the CLF/CBF machinery.
//
//   x = (v, z): follower speed, gap to the lead car (lead speed v₀ constant), u: wheel force
//   in units of `force_unit` (default the vehicle weight m·g, so |u| ≤ 0.3 — a well-scaled
//   program; force_unit = 1 gives newtons, the paper's units)
//   ẋ = [−F_r(v)/m ; v₀ − v] + [force_unit/m ; 0] u,    F_r = f₀ + f₁v + f₂v²
//   CLF  V = (v − v_d)²                          (relative degree 1)
//   CBF  headway: h = z − T_h v                  (relative degree 1: u enters ḣ)
//   CBF  gap:     h = z − d_min                  (relative degree 2: u enters ḧ)
//   |u| ≤ c_a m g (accelerate), c_d m g (brake)
//
// Parameters from Table 1 of the paper as used by ChoiJangho/CBF-CLF-Helper (AccBuiltIn):
// m = 1650 kg, f₀ = 0.1 N, f₁ = 5 N·s/m, f₂ = 0.25 N·s²/m², v₀ = 13.89 m/s, v_d = 24 m/s,
// g = 9.81, c_a = c_d = 0.3, T_h = 1.8 s; weights H = 1/m² (per newton²), δ weight 1e-2,
// rates 5.
//
// Usage:
//   namespace acc = hoclbf::models::adaptive_cruise;
//   acc::Parameters p;
//   hoclbf::control::Controller ctrl(acc::make_system(p), {acc::make_clf(p)},
//       {acc::headway_cbf(p)}, acc::make_limits(p), acc::recommended_settings(p), acc::x0());
#pragma once

#include <Eigen/Core>
#include <string>

#include "hoclbf/control/controller.hpp"

namespace hoclbf::models::adaptive_cruise {

struct Parameters {
  double m = 1650.0;    ///< kg
  double f0 = 0.1;      ///< N
  double f1 = 5.0;      ///< N·s/m
  double f2 = 0.25;     ///< N·s²/m²
  double v0 = 13.89;    ///< lead speed, m/s
  double vd = 24.0;     ///< desired speed, m/s
  double g = 9.81;      ///< m/s²
  double ca = 0.3;      ///< acceleration limit factor: u ≤ ca·m·g
  double cd = 0.3;      ///< braking limit factor: u ≥ −cd·m·g
  double T_h = 1.8;     ///< headway time, s
  double d_min = 10.0;  ///< minimum gap for the relative-degree-2 CBF, m
  double clf_rate = 5.0;
  double cbf_rate = 1.0;  ///< p of the headway CBF (see docs/control.md: 5 is infeasible here)
  double delta_weight = 1e-2;
  double force_unit = 1650.0 * 9.81;  ///< newtons per unit of u (default m·g)
};

inline control::System make_system(const Parameters& p = {}) {
  return control::System(
      2, 1, {},
      [p](const auto& x, auto& f) {
        const auto& v = x(0);
        f(0) = -(p.f0 + p.f1 * v + p.f2 * v * v) / p.m;
        f(1) = p.v0 - v;
      },
      [k = p.force_unit / p.m](const auto&, auto& B) { B << k, 0.0; });
}

/// V = (v − v_d)² on the group s = v, target v_d.
inline control::ClfSpec make_clf(const Parameters& p = {}) {
  control::ClfSpec clf;
  clf.name = std::string("speed");
  clf.group_dim = 1;
  clf.group = control::VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = Eigen::VectorXd::Constant(1, p.vd);
  clf.scale = 1.0;
  clf.delta_weight = p.delta_weight;
  clf.base.rate_fixed = p.clf_rate;
  return clf;
}

/// h = z − T_h v (relative degree 1).
inline control::CbfSpec headway_cbf(const Parameters& p = {}) {
  control::CbfSpec cbf;
  cbf.name = std::string("headway");
  cbf.relative_degree = 1;
  cbf.h = control::ScalarField([T = p.T_h](const auto& x) { return x(1) - T * x(0); });
  cbf.base.p_fixed = p.cbf_rate;
  return cbf;
}

/// h = z − d_min (relative degree 2: ḣ = v₀ − v, ḧ = (F_r − u)/m).
inline control::CbfSpec gap_cbf(const Parameters& p = {}) {
  control::CbfSpec cbf;
  cbf.name = std::string("gap");
  cbf.relative_degree = 2;
  cbf.h = control::ScalarField([d = p.d_min](const auto& x) { return x(1) - d; });
  return cbf;
}

inline control::InputLimits make_limits(const Parameters& p = {}) {
  control::InputLimits l;
  l.box(0, -p.cd * p.m * p.g / p.force_unit, p.ca * p.m * p.g / p.force_unit, "force");
  return l;
}

/// Base mode (fixed rates, as in the paper), H = 1/m² per newton², i.e. (force_unit/m)².
inline control::ControllerSettings recommended_settings(const Parameters& p = {}) {
  control::ControllerSettings s;
  s.mode = control::Mode::Base;
  const double k = p.force_unit / p.m;
  s.H = Eigen::MatrixXd::Constant(1, 1, k * k);
  return s;
}

/// (v, z) = (20 m/s, 100 m).
inline Eigen::VectorXd x0() {
  return Eigen::Vector2d(20.0, 100.0);
}

}  // namespace hoclbf::models::adaptive_cruise
