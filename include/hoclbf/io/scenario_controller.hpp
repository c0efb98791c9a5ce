// hoclbf::io — the [controller] table of a scenario file, shared by every model builder
// that uses control::Controller (schema: docs/scenarios.md §[controller]).
//
// A builder proposes defaults (its CLF/CBF specs and settings); the table overrides them:
//
//   [controller]
//   mode = "hoclbf"                 # or "base" (c, p fixed: the paper's baseline)
//   input_weight = [1.0, 1.0]       # diagonal of H in uᵀHu
//   [controller.solver]  max_iter = 50, tolerance = 1e-8
//   [controller.clf.V]   rate_min = 1, rate_max = 30, rate_fixed = 20, relaxed = false, kp = 1
//   [controller.cbf.gap] p_max = [10, 10]      # a number applies to every coefficient
//
// Usage (inside a ModelBuilder):
//   auto clfs = model.clfs(); auto cbfs = model.cbfs(); control::ControllerSettings cs;
//   read_controller_table(ctx.controller, clfs, cbfs, cs, m_u);
#pragma once

#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/io/scenario_reader.hpp"

namespace hoclbf::io {

/// Applies [controller] to the given defaults; throws ScenarioError (file:line: key ...).
void read_controller_table(TableReader& controller, std::vector<control::ClfSpec>& clfs,
                           std::vector<control::CbfSpec>& cbfs,
                           control::ControllerSettings& settings, int input_dim);

}  // namespace hoclbf::io
