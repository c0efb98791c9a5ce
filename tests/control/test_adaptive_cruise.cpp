// Adaptive cruise control (Ames et al. 2014) in closed loop: the barrier holds over 20 s, for
// the relative-degree-1 headway CBF and the relative-degree-2 gap CBF.
#include <gtest/gtest.h>

#include <string>

#include "hoclbf/models/adaptive_cruise.hpp"

namespace {

namespace acc = hoclbf::models::adaptive_cruise;
using namespace hoclbf::control;

// 20 s at dt = 0.02 (zero-order hold, RK4 with 10 substeps); returns min h over the run.
double run(Controller& ctrl, const System& sys, const ScalarField& h, double& final_speed) {
  Eigen::VectorXd x = acc::x0();
  double h_min = h(x);
  const double dt = 0.02;
  for (int k = 0; k < 1000; ++k) {
    const StepResult& r = ctrl.step(k * dt, x);
    EXPECT_TRUE(is_solved(r.status)) << "t=" << k * dt << " " << r.message;
    if (!is_solved(r.status)) break;
    const Eigen::VectorXd u = r.u;
    const double hs = dt / 10;
    for (int j = 0; j < 10; ++j) {
      const Eigen::VectorXd k1 = sys.dynamics(x, u), k2 = sys.dynamics(x + 0.5 * hs * k1, u),
                            k3 = sys.dynamics(x + 0.5 * hs * k2, u),
                            k4 = sys.dynamics(x + hs * k3, u);
      x += hs / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      h_min = std::min(h_min, h(x));
    }
  }
  final_speed = x(0);
  return h_min;
}

TEST(AdaptiveCruise, HeadwayBarrierHoldsOverTwentySeconds) {
  const acc::Parameters p;
  Controller ctrl(acc::make_system(p), {acc::make_clf(p)}, {acc::headway_cbf(p)},
                  acc::make_limits(p), acc::recommended_settings(p), acc::x0());
  double v_end = 0.0;
  const double h_min = run(ctrl, acc::make_system(p), acc::headway_cbf(p).h, v_end);
  EXPECT_GE(h_min, -1e-6);
  // Safety wins over the speed CLF: the follower settles near the lead speed, below v_d.
  EXPECT_LT(v_end, p.vd - 5.0);
}

TEST(AdaptiveCruise, RelativeDegreeTwoGapBarrierHoldsInHoclbfMode) {
  const acc::Parameters p;
  ControllerSettings s = acc::recommended_settings(p);
  s.mode = Mode::Hoclbf;
  ClfSpec clf = acc::make_clf(p);
  clf.hoclbf.rate_min = clf.hoclbf.rate_max = p.clf_rate;  // keep the speed CLF as in the paper
  // p̃₁ ∈ [1, 2], p̃₂ ∈ [0.01, 0.25] keeps p̃₁² ≥ 4p̃₂: real negative roots of s² + p̃₁s + p̃₂,
  // which the invariance argument needs (method.md §3); the program maximises p̃ within.
  CbfSpec gap = acc::gap_cbf(p);
  gap.hoclbf.p_min_k = {1.0, 0.01};
  gap.hoclbf.p_max_k = {2.0, 0.25};
  gap.hoclbf.reward = 1e-3;
  Controller ctrl(acc::make_system(p), {clf}, {gap}, acc::make_limits(p), s, acc::x0());
  double v_end = 0.0;
  const double h_min = run(ctrl, acc::make_system(p), gap.h, v_end);
  EXPECT_GE(h_min, -1e-6);
  EXPECT_EQ(ctrl.result().cbf_real_negative_roots[0], 1);
}

TEST(AdaptiveCruise, HeadwayDeclaredWithRelativeDegreeTwoIsASetupError) {
  const acc::Parameters p;
  CbfSpec cbf = acc::headway_cbf(p);
  cbf.relative_degree = 2;
  try {
    Controller ctrl(acc::make_system(p), {acc::make_clf(p)}, {cbf}, acc::make_limits(p),
                    acc::recommended_settings(p), acc::x0());
    FAIL() << "expected SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("relative degree of headway is lower than declared"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
