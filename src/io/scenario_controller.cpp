// The [controller] table, one grammar for every model (docs/scenarios.md §[controller]).
#include "hoclbf/io/scenario_controller.hpp"

#include <algorithm>

namespace hoclbf::io {

namespace {
std::string names_of(const auto& specs) {
  std::string out;
  for (const auto& s : specs) out += (out.empty() ? "\"" : ", \"") + s.name + "\"";
  return out.empty() ? std::string("none") : out;
}

// A per-coefficient CBF setting: a number (all coefficients) or an array of m numbers.
void read_coefficients(TableReader& t, const char* key, int m, double& scalar,
                       std::vector<double>& per_k, Check check) {
  if (!t.has(key)) return;
  if (!t.is_array(key)) {  // a number applies to every coefficient
    scalar = t.number(key, check);
    per_k.clear();
    return;
  }
  const Eigen::VectorXd v = t.vector(key, m, check);
  if (m == 1) {
    scalar = v(0);
    per_k.clear();
  } else {
    per_k.assign(v.data(), v.data() + v.size());
  }
}
}  // namespace

void read_controller_mode(TableReader& c, control::Mode& mode) {
  const std::string text =
      c.choice("mode", {"hoclbf", "base"}, mode == control::Mode::Base ? "base" : "hoclbf");
  mode = text == "base" ? control::Mode::Base : control::Mode::Hoclbf;
}

void read_solver_table(TableReader& c, conic::Settings& s) {
  TableReader solver = c.table("solver");
  s.max_iter = static_cast<int>(solver.integer("max_iter", s.max_iter, 1, kMaxSolverIterations));
  if (solver.has("tolerance")) {
    const double tol = solver.number("tolerance", Check::Positive);
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = tol;
    s.tol_infeas_abs = s.tol_infeas_rel = tol;
  }
  solver.finish();
}

void read_clf_tables(TableReader& c, std::vector<control::ClfSpec>& clfs) {
  TableReader clf_tables = c.table("clf");
  for (const auto& key : clf_tables.keys()) {
    auto it = std::find_if(clfs.begin(), clfs.end(), [&](const auto& x) { return x.name == key; });
    if (it == clfs.end())
      clf_tables.fail(key, "is not a CLF of this model (CLFs: " + names_of(clfs) + ")");
    TableReader t = clf_tables.table(key);
    control::ClfSpec& spec = *it;
    spec.relaxed = t.boolean("relaxed", spec.relaxed);
    spec.delta_weight = t.number("delta_weight", spec.delta_weight, Check::Positive);
    spec.hoclbf.rate_reward = t.number("rate_reward", spec.hoclbf.rate_reward, Check::NonNegative);
    spec.hoclbf.rate_min = t.number("rate_min", spec.hoclbf.rate_min, Check::NonNegative);
    spec.hoclbf.rate_max = t.number("rate_max", spec.hoclbf.rate_max, Check::Positive);
    spec.base.rate_fixed = t.number("rate_fixed", spec.base.rate_fixed, Check::NonNegative);
    spec.scale = t.number("scale", spec.scale, Check::Positive);
    spec.gains.kp = t.number("kp", spec.gains.kp, Check::NonNegative);
    spec.gains.ki = t.number("ki", spec.gains.ki, Check::NonNegative);
    spec.gains.kd = t.number("kd", spec.gains.kd, Check::NonNegative);
    if (spec.hoclbf.rate_min > spec.hoclbf.rate_max)
      t.fail(t.has("rate_min") ? "rate_min" : "rate_max",
             "must satisfy rate_min <= rate_max, got " + format_number(spec.hoclbf.rate_min) +
                 " > " + format_number(spec.hoclbf.rate_max));
    t.finish();
  }
}

void read_cbf_tables(TableReader& c, std::vector<control::CbfSpec>& cbfs,
                     const CbfTableKeys& model_keys) {
  TableReader cbf_tables = c.table("cbf");
  for (const auto& key : cbf_tables.keys()) {
    auto it = std::find_if(cbfs.begin(), cbfs.end(), [&](const auto& x) { return x.name == key; });
    if (it == cbfs.end())
      cbf_tables.fail(key, "is not a CBF of this model (CBFs: " + names_of(cbfs) + ")");
    TableReader t = cbf_tables.table(key);
    control::CbfSpec& spec = *it;
    if (model_keys) model_keys(t, spec);
    const int m = control::class_k_count(spec);
    read_coefficients(t, "reward", m, spec.hoclbf.reward, spec.hoclbf.reward_k, Check::NonNegative);
    read_coefficients(t, "p_min", m, spec.hoclbf.p_min, spec.hoclbf.p_min_k, Check::NonNegative);
    read_coefficients(t, "p_max", m, spec.hoclbf.p_max, spec.hoclbf.p_max_k, Check::Positive);
    read_coefficients(t, "p_fixed", m, spec.base.p_fixed, spec.base.p_fixed_k, Check::NonNegative);
    for (int k = 0; k < m; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const double lo = spec.hoclbf.p_min_k.empty() ? spec.hoclbf.p_min : spec.hoclbf.p_min_k[uk];
      const double hi = spec.hoclbf.p_max_k.empty() ? spec.hoclbf.p_max : spec.hoclbf.p_max_k[uk];
      if (lo > hi)
        t.fail(t.has("p_min") ? "p_min" : "p_max",
               "must satisfy p_min <= p_max (coefficient " + std::to_string(k + 1) + "), got " +
                   format_number(lo) + " > " + format_number(hi));
    }
    t.finish();
  }
}

void read_controller_table(TableReader& c, std::vector<control::ClfSpec>& clfs,
                           std::vector<control::CbfSpec>& cbfs, control::ControllerSettings& s,
                           int input_dim) {
  read_controller_mode(c, s.mode);
  if (c.has("input_weight")) {
    const Eigen::VectorXd w = c.vector("input_weight", input_dim, Check::NonNegative);
    s.H = w.asDiagonal();
  }
  read_solver_table(c, s.solver);
  read_clf_tables(c, clfs);
  read_cbf_tables(c, cbfs);
}

}  // namespace hoclbf::io
