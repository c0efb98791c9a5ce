// hoclbf::models::example1 — the non-affine system of docs/method.md §7, element-wise in ℝ²:
//
//   ẋᵢ = 10xᵢ² − 5xᵢ√uᵢ,  uᵢ ≥ 0,  V = ‖x‖² (one CLF, hard, c = 20 fixed: Base mode).
//
// Augmented-affine form (method.md §1): f = 10x∘x, w = (u₁, u₂, √u₁, √u₂), B = [0 | diag(−5x)].
// The √ atoms are concave; in the CLF (≤) row their coefficients −10xᵢ² are ≤ 0, so
// Theorem 1 holds at every state. Closed form: u = (2x + 2)², x(t) = x₀e^{−10t}.
//
// Usage:
//   namespace ex = hoclbf::models::example1;
//   hoclbf::control::Controller ctrl = ex::make_controller();
//   const auto& r = ctrl.step(0.0, ex::initial_state());   // r.u ≈ (16, 16)
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

#include "hoclbf/control/controller.hpp"

namespace hoclbf::models::example1 {

struct Parameters {
  double growth = 10.0;  ///< f = growth·x²
  double gain = 5.0;     ///< g = −gain·x√u
  double rate = 20.0;    ///< c of the CLF (paper: 20)
};

/// The dynamics in augmented-affine form.
inline control::System make_system(const Parameters& p = {}) {
  using control::Atom;
  return control::System(
      2, 2, {Atom::sqrt("sqrt_u1", 0), Atom::sqrt("sqrt_u2", 1)},
      [a = p.growth](const auto& x, auto& f) { f = a * x.cwiseProduct(x); },
      [k = p.gain](const auto& x, auto& B) {
        B.setZero();
        B(0, 2) = -k * x(0);
        B(1, 3) = -k * x(1);
      });
}

/// V = ‖x‖² (scale 1 on the group s = x, target 0), hard (δ ≡ 0), c = rate.
inline control::ClfSpec make_clf(const Parameters& p = {}) {
  control::ClfSpec clf;
  clf.name = std::string("V");  // move-assign: GCC 12 -Wrestrict misfires on a short literal
  clf.relative_degree = 1;
  clf.group_dim = 2;
  clf.group = control::VectorField([](const auto& x, auto& s) { s = x; });
  clf.target = Eigen::Vector2d::Zero();
  clf.scale = 1.0;
  clf.relaxed = false;
  clf.base.rate_fixed = p.rate;
  return clf;
}

/// u ≥ 0 (also implied by the √ hypograph cones).
inline control::InputLimits make_limits() {
  control::InputLimits l;
  l.box(0, 0.0, std::numeric_limits<double>::infinity());
  l.box(1, 0.0, std::numeric_limits<double>::infinity());
  return l;
}

inline Eigen::VectorXd initial_state() {
  return Eigen::Vector2d(1.0, 1.0);
}

/// Base mode (c fixed), min ‖u‖², hard CLF.
inline control::Controller make_controller(const Parameters& p = {},
                                           control::ControllerSettings settings = {}) {
  settings.mode = control::Mode::Base;
  return control::Controller(make_system(p), {make_clf(p)}, {}, make_limits(), settings,
                             initial_state());
}

}  // namespace hoclbf::models::example1
