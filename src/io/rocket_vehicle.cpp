// The rocket's vehicle parameters from a scenario table (include/hoclbf/io/rocket_vehicle.hpp).
#include "hoclbf/io/rocket_vehicle.hpp"

#include <numbers>
#include <stdexcept>
#include <string>

namespace hoclbf::io {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// An angle in degrees within (0, hi) or (0, hi], converted to radians. A missing key gives
// the fallback converted to degrees and back, as every vehicle reader has always done.
double angle_deg(TableReader& t, std::string_view key, double fallback_rad, double hi,
                 bool hi_included) {
  const double deg = t.number(key, fallback_rad / kDeg);
  if (!(deg > 0.0 && (hi_included ? deg <= hi : deg < hi)))
    t.fail(key, "must be in (0, " + format_number(hi) + (hi_included ? "]" : ")") + ", got " +
                    format_number(deg));
  return kDeg * deg;
}

}  // namespace

models::Rocket6DoFParameters read_rocket_vehicle(TableReader& t,
                                                 const models::Rocket6DoFParameters& defaults) {
  models::Rocket6DoFParameters v = defaults;
  v.g_I = t.vector("g_I", 3, v.g_I);
  v.alpha = t.number("alpha", v.alpha, Check::NonNegative);
  v.m_dry = t.number("m_dry", v.m_dry, Check::Positive);
  v.m_wet = t.number("m_wet", v.m_wet, Check::Positive);
  if (!(v.m_wet >= v.m_dry))
    t.fail("m_wet",
           "must be >= m_dry = " + format_number(v.m_dry) + ", got " + format_number(v.m_wet));
  const Eigen::Vector3d J_diag = t.vector("J_diag", 3, v.J.diagonal(), Check::Positive);
  v.J = J_diag.asDiagonal();
  v.r_T = t.vector("r_T", 3, v.r_T);
  v.T_min = t.number("T_min", v.T_min, Check::NonNegative);
  v.T_max = t.number("T_max", v.T_max, Check::Positive);
  if (!(v.T_max > v.T_min))
    t.fail("T_max",
           "must be > T_min = " + format_number(v.T_min) + ", got " + format_number(v.T_max));
  v.gimbal_max = angle_deg(t, "gimbal_max_deg", v.gimbal_max, 90.0, false);
  v.omega_max = kDeg * t.number("omega_max_deg", v.omega_max / kDeg, Check::Positive);
  v.glide_slope = angle_deg(t, "glide_slope_deg", v.glide_slope, 90.0, true);
  v.roll_torque_max = t.number("roll_torque_max", v.roll_torque_max, Check::NonNegative);
  v.glide_slope_ground_radius =
      t.number("glide_slope_ground_radius", v.glide_slope_ground_radius, Check::NonNegative);
  // The model's own check, for what the key-by-key ranges cannot see (a gimbal limit just
  // under 90° that rounds to π/2 in radians).
  try {
    models::validate(v);
  } catch (const std::invalid_argument& e) {
    // "Rocket6DoFParameters.gimbal_max = …": at the key that sets the field.
    const std::string msg = e.what();
    std::string field = msg.substr(msg.find('.') + 1);
    field = field.substr(0, field.find_first_of(" =("));
    for (const auto& [name, key] :
         {std::pair{"J", "J_diag"}, std::pair{"gimbal_max", "gimbal_max_deg"},
          std::pair{"omega_max", "omega_max_deg"}, std::pair{"glide_slope", "glide_slope_deg"}})
      if (field == name) field = key;
    if (t.has(field)) t.fail(field, msg);
    t.fail_table(msg);
  }
  return v;
}

}  // namespace hoclbf::io
