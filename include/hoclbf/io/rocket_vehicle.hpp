// hoclbf::io — the 6-DoF rocket's vehicle parameters in a scenario table: one reader with one
// set of ranges for every file that describes the vehicle ([model] of the rocket6dof
// scenarios, docs/rocket.md; [vehicle] of the SCvx scenarios, docs/scvx.md §8).
//
// Keys (a missing key keeps the value of `defaults`):
//   g_I [3]            gravity, inertial frame              finite
//   alpha              mass flow per unit thrust            >= 0
//   m_dry, m_wet       dry and wet mass                     m_dry > 0, m_wet >= m_dry
//   J_diag [3]         principal inertia                    > 0
//   r_T [3]            thrust point from the CoM, body      finite
//   T_min, T_max       thrust bounds                        T_min >= 0, T_max > T_min
//   gimbal_max_deg     gimbal limit δ_max [deg]             in (0, 90)
//   omega_max_deg      angular rate limit [deg/time unit]   > 0
//   glide_slope_deg    glide-slope half-angle γ [deg]       in (0, 90] (90: no constraint)
//   roll_torque_max    roll-torque limit τ_max               >= 0 (0: no roll control)
//   glide_slope_ground_radius  R_g, the glide-slope cone's radius at the pad's plane
//                      (apex R_g cot γ below the pad)       >= 0 (0: apex at the pad)
// These are the ranges models::validate(Rocket6DoFParameters) accepts, checked key by key
// so an error names file, line and key: "x.toml:16: model.gimbal_max_deg must be in (0, 90),
// got 95".
//
// Usage:
//   io::TableReader model = root.table("model");
//   settings.vehicle = io::read_rocket_vehicle(model, settings.vehicle);
//   ...                      // the table's other keys
//   model.finish();          // unknown keys: left to the caller, who knows the whole table
#pragma once

#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/models/rocket6dof.hpp"

namespace hoclbf::io {

/// Reads the vehicle keys above from `table` over `defaults` and marks them read. Throws
/// ScenarioError "file:line: path.key message" on a wrong type or a value out of range.
models::Rocket6DoFParameters read_rocket_vehicle(TableReader& table,
                                                 const models::Rocket6DoFParameters& defaults = {});

}  // namespace hoclbf::io
