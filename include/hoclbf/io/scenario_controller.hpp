// hoclbf::io — the [controller] table of a scenario file: one grammar for every model built
// on control::Controller (schema: docs/scenarios.md §[controller]).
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
// A model whose settings are not a ControllerSettings (the rocket: thrust_weight instead of
// input_weight) calls the pieces — read_controller_mode, read_solver_table, read_clf_tables,
// read_cbf_tables — and reads its own extra keys beside them.
#pragma once

#include <functional>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "hoclbf/control/controller.hpp"
#include "hoclbf/io/scenario_reader.hpp"

namespace hoclbf::io {

/// Applies [controller] to the given defaults: mode, input_weight (input_dim entries) and
/// the pieces below. Throws ScenarioError (file:line: key ...).
void read_controller_table(TableReader& controller, std::vector<control::ClfSpec>& clfs,
                           std::vector<control::CbfSpec>& cbfs,
                           control::ControllerSettings& settings, int input_dim);

/// `mode` = "hoclbf" | "base"; absent: `mode` is kept.
void read_controller_mode(TableReader& controller, control::Mode& mode);

/// [controller.solver]: max_iter (integer ≥ 1), tolerance (> 0: every gap, feasibility and
/// infeasibility tolerance).
void read_solver_table(TableReader& controller, conic::Settings& solver);

/// [controller.clf.<name>] for the CLFs in `clfs` (relaxed, delta_weight, rate_reward,
/// rate_min, rate_max, rate_fixed, scale, kp, ki, kd). A name not in `clfs` is an error that
/// lists them.
void read_clf_tables(TableReader& controller, std::vector<control::ClfSpec>& clfs);

/// [controller.cbf.<name>] for the CBFs in `cbfs` (reward, p_min, p_max, p_fixed: a number
/// for every coefficient, or an array of control::class_k_count numbers — the relative
/// degree, or 1 with a nonlinear first class-K function). A number, or an array of
/// one for relative degree 1, sets the scalar and clears the per-coefficient vector; an
/// array of m > 1 sets the vector. A name not in `cbfs` is an error that lists them.
/// `model_keys`, when set, is called with each table and its spec before the coefficients
/// are read: a model reads its own keys there (the rocket's glide-slope `braking`), which
/// may change the spec's number of coefficients (control::class_k_count).
using CbfTableKeys = std::function<void(TableReader& table, control::CbfSpec& spec)>;
void read_cbf_tables(TableReader& controller, std::vector<control::CbfSpec>& cbfs,
                     const CbfTableKeys& model_keys = {});

}  // namespace hoclbf::io
