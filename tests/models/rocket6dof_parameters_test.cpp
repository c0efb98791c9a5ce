// Rocket6DoF parameters: the documented defaults (docs/method.md §8) and setup-time errors
// that name the offending field, index and value.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "hoclbf/models/rocket6dof.hpp"

namespace {

using hoclbf::models::Rocket6DoF;
using hoclbf::models::Rocket6DoFParameters;

double deg(double d) {
  return d * std::numbers::pi / 180.0;
}

TEST(Rocket6DoFParameters, DefaultsAreTheNondimensionalSzmukSetOfMethodSection8) {
  const Rocket6DoFParameters p;
  EXPECT_EQ(p.g_I, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(p.m_wet, 2.0);
  EXPECT_EQ(p.m_dry, 1.0);
  EXPECT_EQ(p.J, 0.01 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(p.r_T, Eigen::Vector3d(0, 0, -0.01));
  EXPECT_EQ(p.T_min, 0.3);
  EXPECT_EQ(p.T_max, 5.0);
  EXPECT_NEAR(p.gimbal_max, deg(20), 1e-15);
  EXPECT_NEAR(p.omega_max, deg(60), 1e-15);
  EXPECT_NEAR(p.glide_slope, deg(70), 1e-15);  // 20° from horizontal
  EXPECT_EQ(p.alpha, 0.01);
  EXPECT_NO_THROW(Rocket6DoF{p});
}

struct BadCase {
  std::function<void(Rocket6DoFParameters&)> corrupt;
  std::string expected_in_message;
};

TEST(Rocket6DoFParameters, InvalidFieldThrowsErrorNamingFieldAndValue) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<BadCase> cases{
      {[](auto& p) { p.m_dry = -1.0; }, "m_dry = -1"},
      {[](auto& p) { p.m_wet = 0.5; }, "m_wet = 0.5"},
      {[](auto& p) { p.alpha = -0.1; }, "alpha = -0.1"},
      {[&](auto& p) { p.g_I(2) = nan; }, "g_I(2) = nan"},
      {[](auto& p) { p.r_T(0) = std::numeric_limits<double>::infinity(); }, "r_T(0) = inf"},
      {[](auto& p) { p.J(0, 1) = 0.002; }, "J(0,1) = 0.002"},
      {[](auto& p) { p.J(2, 2) = -0.01; }, "J = "},
      {[](auto& p) { p.T_min = -0.3; }, "T_min = -0.3"},
      {[](auto& p) { p.T_max = 0.2; }, "T_max = 0.2"},
      {[](auto& p) { p.gimbal_max = 0.0; }, "gimbal_max = 0"},
      {[](auto& p) { p.omega_max = -1.0; }, "omega_max = -1"},
      {[](auto& p) { p.glide_slope = 2.0; }, "glide_slope = 2"},
  };
  for (const auto& c : cases) {
    Rocket6DoFParameters p;
    c.corrupt(p);
    try {
      Rocket6DoF rocket(p);
      ADD_FAILURE() << "no error for " << c.expected_in_message;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("Rocket6DoFParameters." + c.expected_in_message), std::string::npos)
          << what;
    }
  }
}

TEST(Rocket6DoFParameters, NinetyDegreeGlideSlopeMeaningNoConstraintIsAccepted) {
  Rocket6DoFParameters p;
  p.glide_slope = std::numbers::pi / 2.0;
  EXPECT_NO_THROW(Rocket6DoF{p});
}

}  // namespace
