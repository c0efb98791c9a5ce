// Lie derivatives by nested forward-mode AD, checked against the closed forms of
// docs/method.md §2 (V̈ = s̈ᵀ(s − s_d) + ‖ṡ‖²), hand-derived derivatives, and central finite
// differences along the flow.
#include "hoclbf/control/lie_derivatives.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using namespace hoclbf::control;
using Eigen::VectorXd;

// ṗ = v, v̇ = u.
System double_integrator() {
  return System(
      2, 1, {}, [](const auto& x, auto& f) { f << x(1), 0.0 * x(1); },
      [](const auto&, auto& B) { B << 0.0, 1.0; });
}

// θ̈ = −(g/l) sin θ − b θ̇ + u/(m l²).
constexpr double kG = 9.81, kL = 0.7, kB = 0.3, kM = 1.2;
System pendulum() {
  return System(
      2, 1, {},
      [](const auto& x, auto& f) {
        using std::sin;
        f(0) = x(1);
        f(1) = -(kG / kL) * sin(x(0)) - kB * x(1);
      },
      [](const auto&, auto& B) { B << 0.0, 1.0 / (kM * kL * kL); });
}

// Example 1 element-wise (method.md §7): ẋᵢ = 10xᵢ² − 5xᵢ√uᵢ, w = (u₁, u₂, √u₁, √u₂).
System example1() {
  return System(
      2, 2, {Atom::sqrt("sqrt_u1", 0), Atom::sqrt("sqrt_u2", 1)},
      [](const auto& x, auto& f) { f = 10.0 * x.cwiseProduct(x); },
      [](const auto& x, auto& B) {
        B.setZero();
        B(0, 2) = -5.0 * x(0);
        B(1, 3) = -5.0 * x(1);
      });
}

// Chain of K integrators with a nonlinear drift term in the last state, u enters last.
System chain(int k) {
  return System(
      k, 1, {},
      [k](const auto& x, auto& f) {
        using std::sin;
        for (int i = 0; i + 1 < k; ++i) f(i) = x(i + 1);
        f(k - 1) = 0.5 * sin(x(0)) * x(k - 1);
      },
      [k](const auto&, auto& B) {
        B.setZero();
        B(k - 1, 0) = 1.0;
      });
}

// ψ_k by central differences of the AD ψ_{k−1} along f: independent of the nesting.
double fd_psi(LieDerivativeEngine& eng, const System& sys, const ScalarField& h, int k,
              const VectorXd& x) {
  VectorXd f(sys.state_dim());
  sys.drift(x, f);
  const double eps = 1e-6;
  return (eng.psi(h, k - 1, x + eps * f) - eng.psi(h, k - 1, x - eps * f)) / (2 * eps);
}

TEST(LieDerivatives, DoubleIntegratorClfMatchesClosedForm) {
  // V = ½(p − p_d)²: V̇ = v(p − p_d), V̈ = u(p − p_d) + v² (method.md §2).
  const System sys = double_integrator();
  const double pd = 0.4;
  ScalarField V([pd](const auto& x) { return 0.5 * (x(0) - pd) * (x(0) - pd); });
  LieDerivativeEngine eng(sys);
  LieDerivatives d(2, 1);
  const VectorXd x = (VectorXd(2) << 1.5, -0.7).finished();
  eng.set_state(x);
  eng.evaluate(V, d);
  EXPECT_NEAR(d.psi(0), 0.5 * 1.1 * 1.1, 1e-15);
  EXPECT_NEAR(d.psi(1), -0.7 * 1.1, 1e-15);
  EXPECT_NEAR(d.a0, 0.49, 1e-15);
  EXPECT_NEAR(d.a(0), 1.1, 1e-15);
}

TEST(LieDerivatives, PendulumBarrierMatchesHandDerivation) {
  // h = θ_max² − θ²: ḣ = −2θω, ḧ = −2ω² − 2θ(−(g/l) sin θ − bω) − 2θ u/(ml²).
  const System sys = pendulum();
  ScalarField h([](const auto& x) { return 0.25 - x(0) * x(0); });
  LieDerivativeEngine eng(sys);
  LieDerivatives d(2, 1);
  const double th = 0.3, om = -1.1;
  eng.set_state((VectorXd(2) << th, om).finished());
  eng.evaluate(h, d);
  EXPECT_NEAR(d.psi(0), 0.25 - th * th, 1e-15);
  EXPECT_NEAR(d.psi(1), -2 * th * om, 1e-15);
  EXPECT_NEAR(d.a0, -2 * om * om - 2 * th * (-(kG / kL) * std::sin(th) - kB * om), 1e-13);
  EXPECT_NEAR(d.a(0), -2 * th / (kM * kL * kL), 1e-15);
}

TEST(LieDerivatives, Example1ClfCoefficientsMatchMethodSection7) {
  // V = ‖x‖²: V̇ = Σ 20xᵢ³ − 10xᵢ²√uᵢ → a₀ = 20Σxᵢ³, a = (0, 0, −10x₁², −10x₂²).
  const System sys = example1();
  ScalarField V([](const auto& x) { return x.squaredNorm(); });
  LieDerivativeEngine eng(sys);
  LieDerivatives d(1, 4);
  const VectorXd x = (VectorXd(2) << 0.8, -0.3).finished();
  eng.set_state(x);
  eng.evaluate(V, d);
  EXPECT_NEAR(d.psi(0), 0.73, 1e-15);
  EXPECT_NEAR(d.a0, 20 * (0.512 - 0.027), 1e-13);
  EXPECT_EQ(d.a(0), 0.0);
  EXPECT_EQ(d.a(1), 0.0);
  EXPECT_NEAR(d.a(2), -10 * 0.64, 1e-14);
  EXPECT_NEAR(d.a(3), -10 * 0.09, 1e-14);
}

TEST(LieDerivatives, ThirdOrderChainMatchesHandDerivation) {
  // Triple integrator p, v, a (u = jerk), h = sin p: ψ₁ = v cos p, ψ₂ = a cos p − v² sin p,
  // ψ₃ = u cos p − 3 v a sin p − v³ cos p (drift term of the chain set to zero here).
  const System sys(
      3, 1, {}, [](const auto& x, auto& f) { f << x(1), x(2), 0.0 * x(2); },
      [](const auto&, auto& B) { B << 0.0, 0.0, 1.0; });
  ScalarField h([](const auto& x) {
    using std::sin;
    return sin(x(0));
  });
  LieDerivativeEngine eng(sys);
  LieDerivatives d(3, 1);
  const double p = 0.6, v = -0.4, a = 1.3;
  eng.set_state((VectorXd(3) << p, v, a).finished());
  eng.evaluate(h, d);
  EXPECT_NEAR(d.psi(1), v * std::cos(p), 1e-15);
  EXPECT_NEAR(d.psi(2), a * std::cos(p) - v * v * std::sin(p), 1e-15);
  EXPECT_NEAR(d.a0, -3 * v * a * std::sin(p) - v * v * v * std::cos(p), 1e-14);
  EXPECT_NEAR(d.a(0), std::cos(p), 1e-15);
}

TEST(LieDerivatives, EveryOrderMatchesFiniteDifferencesAlongTheFlow) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int m = 1; m <= kMaxRelativeDegree; ++m) {
    const System sys = chain(m);
    ScalarField h([](const auto& x) {
      using std::exp;
      return exp(0.3 * x(0)) + x(0) * x(0) * x(0);
    });
    LieDerivativeEngine eng(sys);
    LieDerivatives d(m, 1);
    for (int trial = 0; trial < 3; ++trial) {
      VectorXd x(m);
      for (int i = 0; i < m; ++i) x(i) = U(gen);
      eng.set_state(x);
      eng.evaluate(h, d);
      for (int k = 1; k < m; ++k)
        EXPECT_NEAR(d.psi(k), fd_psi(eng, sys, h, k, x), 1e-7 * (1 + std::abs(d.psi(k))))
            << "m=" << m << " k=" << k;
      // h⁽ᵐ⁾ = a₀ + aᵀw against the central difference of ψ_{m−1} along f + B w.
      const VectorXd w = VectorXd::Constant(1, U(gen));
      const VectorXd xdot = sys.dynamics(x, w);
      const double eps = 1e-6;
      const double fd =
          (eng.psi(h, m - 1, x + eps * xdot) - eng.psi(h, m - 1, x - eps * xdot)) / (2 * eps);
      EXPECT_NEAR(d.a0 + d.a.dot(w), fd, 1e-6 * (1 + std::abs(fd))) << "m=" << m;
    }
  }
}

TEST(LieDerivatives, GradientMatchesFiniteDifferences) {
  const System sys = pendulum();
  ScalarField h([](const auto& x) {
    using std::cos;
    return cos(x(0)) * x(1) * x(1);
  });
  LieDerivativeEngine eng(sys);
  const VectorXd x = (VectorXd(2) << 0.4, 0.9).finished();
  VectorXd g(2);
  eng.gradient(h, 1, x, g);
  for (int i = 0; i < 2; ++i) {
    VectorXd e = VectorXd::Zero(2);
    e(i) = 1e-6;
    const double fd = (eng.psi(h, 1, x + e) - eng.psi(h, 1, x - e)) / 2e-6;
    EXPECT_NEAR(g(i), fd, 1e-7);
  }
}

TEST(LieDerivatives, DeclaringTooHighARelativeDegreeIsASetupError) {
  const System sys = double_integrator();
  ScalarField h([](const auto& x) { return 1.0 - x(0); });  // relative degree 2
  LieDerivativeEngine eng(sys);
  const std::vector<VectorXd> states = {(VectorXd(2) << 0.1, 0.2).finished(),
                                        (VectorXd(2) << -0.5, 1.0).finished()};
  EXPECT_NO_THROW(eng.check_relative_degree(h, 2, "wall", states, 1e-8));
  EXPECT_NO_THROW(eng.check_relative_degree(h, 1, "wall", states, 1e-8));
  try {
    eng.check_relative_degree(h, 3, "wall", states, 1e-8);
    FAIL() << "expected SetupError";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("relative degree of wall is lower than declared"),
              std::string::npos)
        << e.what();
  }
}

TEST(LieDerivatives, NonFiniteDerivativeAtASampleStateIsASetupError) {
  const System sys = double_integrator();
  ScalarField h([](const auto& x) {
    using std::sqrt;
    return sqrt(x(0));  // infinite slope at p = 0
  });
  LieDerivativeEngine eng(sys);
  const std::vector<VectorXd> states = {(VectorXd(2) << 0.0, 1.0).finished()};
  EXPECT_THROW(eng.check_relative_degree(h, 1, "root", states, 1e-8), SetupError);
}

}  // namespace
