// Numbers in messages (include/hoclbf/math/format.hpp).
#include "hoclbf/math/format.hpp"

#include <charconv>
#include <cmath>

namespace hoclbf::math {

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0.0 ? "inf" : "-inf";
  // std::to_chars, not snprintf: the same text whatever the C locale's decimal point.
  char buf[32];  // the longest of either form, "-2.2250738585072014e-308", has 24 characters
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  double back = 0.0;
  std::from_chars(buf, r.ptr, back);
  if (back != v) r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace hoclbf::math
