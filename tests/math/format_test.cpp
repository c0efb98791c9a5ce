// math::format_number: the numbers in every layer's messages (include/hoclbf/math/format.hpp).
#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <string>

#include "hoclbf/math/format.hpp"

namespace {

using hoclbf::math::format_number;

TEST(FormatNumber, HugeNumberIsShortNotThreeHundredDigits) {
  EXPECT_EQ(format_number(1e308), "1e+308");
  EXPECT_EQ(format_number(-1e308), "-1e+308");
}

TEST(FormatNumber, NanAndInfinitiesAreSpelledOut) {
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(FormatNumber, ShortDecimalsPrintAsWritten) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(-0.01), "-0.01");
  EXPECT_EQ(format_number(1e-8), "1e-08");
  EXPECT_EQ(format_number(20.0), "20");
  EXPECT_EQ(format_number(123456.0), "123456");
}

TEST(FormatNumber, ValueNeedingMoreThanSixDigitsKeepsThemAll) {
  // "%.6g" would print 1 and hide why 1.0000001 fails a bound of 1.
  EXPECT_EQ(format_number(1.0000001), "1.0000001");
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
}

TEST(FormatNumber, EveryFiniteTextReadsBackAsTheSameDouble) {
  for (const double v :
       {0.1, 1.0 / 3.0, 1e308, 5e-324, -2.2250738585072014e-308, 89.999, 1234567.0, 6.02214076e23})
    EXPECT_EQ(std::strtod(format_number(v).c_str(), nullptr), v) << format_number(v);
}

}  // namespace
