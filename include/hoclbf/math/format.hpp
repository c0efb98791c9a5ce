// hoclbf::math — numbers in messages (error texts, validation failures, progress lines)
//
// format_number gives a short, locale-independent text for a double that every layer can put
// into a message: "%.6g" when those six digits read back as the same double ("0.1", "1e+308",
// "-2.5"), else the shortest text that does (so a violated bound is never hidden: 1.0000001
// against a limit of 1 prints "1.0000001", not "1"); "nan", "inf" and "-inf" for the rest.
// It never prints the 309 digits std::to_string(1e308) does.
//
// Usage:
//   throw std::invalid_argument("dt must be > 0, got " + hoclbf::math::format_number(dt));
#pragma once

#include <string>

namespace hoclbf::math {

/// "%.6g" text of v if it reads back as v, else its shortest round-trip text; "nan", "inf",
/// "-inf" for non-finite values. Locale-independent; allocates the returned string.
std::string format_number(double v);

}  // namespace hoclbf::math
