// Interior shift of the initial point (src/conic/cones.cpp shift_to_cone, docs/conic.md §Initial
// point): Clarabel's rule, one common shift by a multiple of e so that the worst block reaches
// margin target = max(1, 0.1·Σ positive margins / ν). Expected vectors are worked out by hand.
#include <gtest/gtest.h>

#include <vector>

#include "cones.hpp"

namespace hoclbf::conic::detail {
namespace {

const std::vector<Cone> kOrthant2Soc3 = {{ConeType::Nonnegative, 2}, {ConeType::SecondOrder, 3}};

TEST(ConicCones, ShiftLeavesVectorWithTargetMarginUnchanged) {
  // Margins 3, 4 (orthant) and 5 − 1 = 4 (SOC); target = max(1, 0.1·11/3) = 1 ≤ 3.
  const ConeLayout L = make_cone_layout(kOrthant2Soc3);
  std::vector<double> v = {3.0, 4.0, 5.0, 1.0, 0.0};
  const std::vector<double> before = v;
  shift_to_cone(L, v.data(), true);
  EXPECT_EQ(v, before);
}

TEST(ConicCones, ShiftMovesEveryBlockByTheSameAmountUntilTheWorstHasMarginOne) {
  // Margins −2 (orthant) and 0 − ‖(3, 4)‖ = −5 (SOC); positive margins sum 5, target = 1:
  // every block moves by 5 + 1 = 6 along e (orthant rows and the SOC's t).
  const ConeLayout L = make_cone_layout(kOrthant2Soc3);
  std::vector<double> v = {-2.0, 5.0, 0.0, 3.0, 4.0};
  shift_to_cone(L, v.data(), true);
  const std::vector<double> expected = {4.0, 11.0, 6.0, 3.0, 4.0};
  EXPECT_EQ(v, expected);
}

TEST(ConicCones, ShiftRaisesSmallPositiveMarginToScaledTarget) {
  // Margins 100, 200, 0.5 (one orthant block of 3 rows, ν = 3): target = 0.1·300.5/3, the
  // smallest entry is lifted exactly to it.
  const ConeLayout L = make_cone_layout({{ConeType::Nonnegative, 3}});
  std::vector<double> v = {100.0, 200.0, 0.5};
  shift_to_cone(L, v.data(), false);
  const double target = 0.1 * 300.5 / 3.0;
  EXPECT_DOUBLE_EQ(v[2], target);
  EXPECT_DOUBLE_EQ(v[0], 100.0 + (target - 0.5));
  EXPECT_DOUBLE_EQ(v[1], 200.0 + (target - 0.5));
}

TEST(ConicCones, ShiftZeroesZeroConeRowsOnlyForThePrimalSlack) {
  const ConeLayout L = make_cone_layout({{ConeType::Zero, 2}, {ConeType::Nonnegative, 1}});
  std::vector<double> s = {0.7, -0.3, 2.0};
  std::vector<double> z = s;
  shift_to_cone(L, s.data(), true);
  shift_to_cone(L, z.data(), false);
  EXPECT_EQ(s, (std::vector<double>{0.0, 0.0, 2.0}));
  EXPECT_EQ(z, (std::vector<double>{0.7, -0.3, 2.0}));
}

}  // namespace
}  // namespace hoclbf::conic::detail
