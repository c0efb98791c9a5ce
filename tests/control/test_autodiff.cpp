// hoclbf::math::Dual against analytic derivatives and central finite differences.
#include "hoclbf/math/autodiff.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>

namespace {

using hoclbf::math::Dual;
using hoclbf::math::value_of;
using D1 = Dual<double>;
using D2 = Dual<D1>;
using D3 = Dual<D2>;

// Central difference of a double function (step chosen for ~1e-10 truncation + round-off).
double central_difference(const std::function<double(double)>& f, double x, double h = 1e-5) {
  return (f(x + h) - f(x - h)) / (2.0 * h);
}

D1 seed(double x) {
  return {x, 1.0};
}

TEST(Dual, ArithmeticDerivativesMatchProductAndQuotientRules) {
  const D1 x = seed(0.7);
  const D1 y(1.3, 0.0);  // constant
  EXPECT_DOUBLE_EQ((x * x).d, 2 * 0.7);
  EXPECT_DOUBLE_EQ((x / y).d, 1.0 / 1.3);
  EXPECT_DOUBLE_EQ((y / x).d, -1.3 / (0.7 * 0.7));
  EXPECT_DOUBLE_EQ((3.0 - x).d, -1.0);
  EXPECT_DOUBLE_EQ((2 * x + 1).d, 2.0);
  EXPECT_DOUBLE_EQ((1.0 / x).d, -1.0 / (0.7 * 0.7));
  D1 z = x;
  z *= x;
  z /= y;
  z += x;
  z -= 2.0;
  EXPECT_DOUBLE_EQ(z.v, 0.7 * 0.7 / 1.3 + 0.7 - 2.0);
  EXPECT_DOUBLE_EQ(z.d, 2 * 0.7 / 1.3 + 1.0);
}

TEST(Dual, ElementaryFunctionsMatchFiniteDifferences) {
  struct Case {
    const char* name;
    std::function<D1(D1)> dual;
    std::function<double(double)> plain;
    double x;
  };
  const Case cases[] = {
      {"sqrt", [](D1 a) { return sqrt(a); }, [](double a) { return std::sqrt(a); }, 0.8},
      {"sin", [](D1 a) { return sin(a); }, [](double a) { return std::sin(a); }, 0.8},
      {"cos", [](D1 a) { return cos(a); }, [](double a) { return std::cos(a); }, 0.8},
      {"tan", [](D1 a) { return tan(a); }, [](double a) { return std::tan(a); }, 0.8},
      {"exp", [](D1 a) { return exp(a); }, [](double a) { return std::exp(a); }, 0.8},
      {"log", [](D1 a) { return log(a); }, [](double a) { return std::log(a); }, 0.8},
      {"abs-", [](D1 a) { return abs(a); }, [](double a) { return std::abs(a); }, -0.8},
      {"abs+", [](D1 a) { return abs(a); }, [](double a) { return std::abs(a); }, 0.8},
      {"atan", [](D1 a) { return atan(a); }, [](double a) { return std::atan(a); }, 0.8},
      {"asin", [](D1 a) { return asin(a); }, [](double a) { return std::asin(a); }, 0.4},
      {"acos", [](D1 a) { return acos(a); }, [](double a) { return std::acos(a); }, 0.4},
      {"pow(x,2.5)", [](D1 a) { return pow(a, 2.5); }, [](double a) { return std::pow(a, 2.5); },
       0.8},
      {"pow(2,x)", [](D1 a) { return pow(2.0, a); }, [](double a) { return std::pow(2.0, a); },
       0.8},
      {"pow(x,x)", [](D1 a) { return pow(a, a); }, [](double a) { return std::pow(a, a); }, 0.8},
      {"atan2(x,1-x)", [](D1 a) { return atan2(a, 1.0 - a); },
       [](double a) { return std::atan2(a, 1.0 - a); }, 0.8},
  };
  for (const auto& c : cases) {
    const D1 r = c.dual(seed(c.x));
    EXPECT_DOUBLE_EQ(r.v, c.plain(c.x)) << c.name;
    EXPECT_NEAR(r.d, central_difference(c.plain, c.x), 1e-8) << c.name;
  }
}

TEST(Dual, NestedDualGivesSecondAndThirdDerivatives) {
  // g(x) = x³ sin x: g'' = 6x sin x + 6x² cos x − x³ sin x, g''' = 6 sin x + 18x cos x
  //   − 9x² sin x − x³ cos x (by hand).
  auto g = [](const auto& x) {
    using std::sin;
    return x * x * x * sin(x);
  };
  const double x = 0.9;
  const D2 y2(D1(x, 1.0), D1(1.0, 0.0));
  const double s = std::sin(x), c = std::cos(x);
  EXPECT_NEAR(g(y2).d.d, 6 * x * s + 6 * x * x * c - x * x * x * s, 1e-13);
  const D3 y3(D2(D1(x, 1.0), D1(1.0, 0.0)), D2(D1(1.0, 0.0), D1(0.0, 0.0)));
  EXPECT_NEAR(g(y3).d.d.d, 6 * s + 18 * x * c - 9 * x * x * s - x * x * x * c, 1e-12);
  EXPECT_DOUBLE_EQ(value_of(g(y3)), x * x * x * s);
}

TEST(Dual, NestedMixedOperandsWithInnerScalar) {
  // D2 ∘ D1 operations treat the D1 as a constant of the outer level.
  const D2 x(D1(2.0, 1.0), D1(1.0, 0.0));
  const D1 k(3.0, 0.5);
  const D2 r = k * x + x / k - k;
  // Outer tangent: k + 1/k (evaluated at the inner level).
  EXPECT_DOUBLE_EQ(r.d.v, 3.0 + 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.v.v, 3.0 * 2.0 + 2.0 / 3.0 - 3.0);
}

TEST(Dual, ComparisonsUseTheValue) {
  const D1 a(1.0, 100.0), b(2.0, -100.0);
  EXPECT_TRUE(a < b);
  EXPECT_TRUE(b > 1.5);
  EXPECT_TRUE(0.5 <= a);
  EXPECT_TRUE(a == D1(1.0, 0.0));
  EXPECT_TRUE(a != b);
  const D2 c(D1(1.0, 3.0), D1(0.0, 0.0));
  EXPECT_TRUE(c >= D1(1.0, -1.0));
}

TEST(Dual, EigenMatrixOfDualsDifferentiatesNormAndProducts) {
  // d/dt ‖M(x + t v)‖ = (M x)ᵀ M v / ‖M x‖.
  Eigen::Matrix3d M;
  M << 1, 2, 0, -1, 3, 1, 0.5, 0, 2;
  const Eigen::Vector3d x(0.3, -0.2, 0.9), v(1.0, 0.5, -0.25);
  Eigen::Matrix<D1, 3, 1> xd;
  for (int i = 0; i < 3; ++i) xd(i) = D1(x(i), v(i));
  const Eigen::Matrix<D1, 3, 1> y = M.cast<D1>() * xd;
  const D1 n = y.norm();
  const Eigen::Vector3d mx = M * x;
  EXPECT_NEAR(n.v, mx.norm(), 1e-15);
  EXPECT_NEAR(n.d, mx.dot(M * v) / mx.norm(), 1e-14);
  // Mixed dual-double scalar multiplication through ScalarBinaryOpTraits.
  const Eigen::Matrix<D1, 3, 1> z = xd * 2.0;
  EXPECT_DOUBLE_EQ(z(1).d, 1.0);
}

TEST(Dual, AllFiniteSeesNanInTheTangent) {
  const D1 bad = sqrt(D1(0.0, 1.0));  // derivative of √x at 0 is infinite
  EXPECT_FALSE(hoclbf::math::all_finite(bad));
  EXPECT_TRUE(hoclbf::math::all_finite(D2(D1(1.0, 2.0), D1(3.0, 4.0))));
}

}  // namespace
