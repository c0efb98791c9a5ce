// What a controller step reports beyond its input (docs/control.md §Diagnostics): the
// Theorem-1 check of every row, the constraints an infeasibility certificate names, and the
// solution's δ, c, p̃ and margins.
#include "controller_impl.hpp"

namespace hoclbf::control {

using detail::kNaN;

// Failure: no NaN input ever; u falls back to the last solved input.
void Controller::Impl::fail(StepStatus status) {
  result.status = status;
  result.u = last_u;
  result.atoms.setConstant(kNaN);
  result.delta.setConstant(kNaN);
  result.c.setConstant(kNaN);
  result.p.setConstant(kNaN);
  result.clf_margin.setConstant(kNaN);
  result.cbf_margin.setConstant(kNaN);
  result.cbf_slack.setConstant(kNaN);
  result.message = message.view();
}

// Theorem 1 (method.md §1) on every row: in a ≤ row a convex atom needs a coefficient ≥ 0
// and a concave one ≤ 0; CBF rows are ≥ rows, so the signs flip. Tiny wrong-sign values are
// round-off of a structural zero: set to 0 (the atom drops out of the row).
bool Controller::Impl::theorem1_check() {
  const double tol = settings.theorem1_tolerance;
  auto check_row = [&](LieDerivatives& d, bool geq_row, const std::string& row_name) {
    const double scale = 1.0 + d.a.cwiseAbs().maxCoeff();
    for (int j = 0; j < n_atoms; ++j) {
      double& coef = d.a(m_u + j);
      const Atom& atom = system.atoms()[j];
      // Required sign in the row as written (≤ for CLF, ≥ for CBF).
      const bool need_nonneg = is_convex(atom.kind) != geq_row;
      const bool wrong = need_nonneg ? coef < 0.0 : coef > 0.0;
      if (!wrong) continue;
      if (std::abs(coef) <= tol * scale) {
        coef = 0.0;
        continue;
      }
      message.clear();
      std::array<char, 256> buf{};
      std::snprintf(buf.data(), buf.size(),
                    "' %s atom '%s' has coefficient %.6g in a %s row (Theorem 1 needs %s)",
                    is_convex(atom.kind) ? "convex" : "concave", atom.name.c_str(), coef,
                    geq_row ? "≥" : "≤", need_nonneg ? "≥ 0" : "≤ 0");
      message.append("nonconvex: row '");
      message.append(row_name);
      message.append(buf.data());
      return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < clfs.size(); ++i)
    if (!check_row(clf_d[i], false, layout.row_names[layout.clf_row[i]])) return false;
  for (std::size_t k = 0; k < cbfs.size(); ++k)
    if (cbf_on[k] && !check_row(cbf_d[k], true, layout.row_names[layout.cbf_row[k]])) return false;
  return true;
}

// Rows carrying certificate weight (|z_i| for orthant rows, ‖z_K‖ for a cone), mapped to
// constraint names; atom-definition rows are always satisfiable and are not named.
void Controller::Impl::name_infeasibility(const conic::Result& r) {
  message.clear();
  message.append("infeasible");
  if (r.z.size() != static_cast<Eigen::Index>(row_constraint.size())) return;
  std::fill(constraint_flag.begin(), constraint_flag.end(), 0);
  // An interior-point certificate is not sparse: opposite bounds (u ≥ lo, u ≤ hi) both carry
  // weight. Their combination has Aᵀ(z_i e_i + z_j e_j) = 0 and adds b_i z_i + b_j z_j ≥ 0,
  // so removing the common part keeps Aᵀz = 0 and bᵀz < 0: still a certificate, and it no
  // longer names the bound that plays no part in the conflict.
  z_work = r.z;
  for (const Program::Data::OppositePair& pr : opposite_pairs) {
    const double eps = std::min(z_work(pr.i), pr.lambda * z_work(pr.j));
    if (eps > 0.0) {
      z_work(pr.i) -= eps;
      z_work(pr.j) -= eps / pr.lambda;
    }
  }
  const double zmax = z_work.cwiseAbs().maxCoeff();
  if (!(zmax > 0.0)) return;
  const double thr = settings.certificate_threshold * zmax;
  int start = 0;
  for (const conic::Cone& c : problem.cones) {
    if (c.type == conic::ConeType::SecondOrder) {
      if (z_work.segment(start, c.dim).norm() > thr && row_constraint[start] >= 0)
        constraint_flag[row_constraint[start]] = 1;
    } else {
      for (int i = start; i < start + c.dim; ++i)
        if (std::abs(z_work(i)) > thr && row_constraint[i] >= 0)
          constraint_flag[row_constraint[i]] = 1;
    }
    start += c.dim;
  }
  bool first = true;
  for (std::size_t id = 0; id < constraint_flag.size(); ++id) {
    if (!constraint_flag[id]) continue;
    message.append(first ? ": " : " vs ");
    message.append(constraint_names[id]);
    first = false;
  }
}

void Controller::Impl::fill_solution(const conic::Result& r) {
  const ProgramLayout& L = layout;
  const bool opt = settings.mode == Mode::Hoclbf;
  result.u = r.x.segment(L.u_offset, m_u);
  result.atoms = r.x.segment(L.atom_offset, n_atoms);
  for (std::size_t i = 0; i < clfs.size(); ++i) {
    result.delta(i) = L.delta_index[i] >= 0 ? r.x(L.delta_index[i]) : 0.0;
    result.c(i) = opt ? r.x(L.c_index[i]) : clfs[i].base.rate_fixed;
    result.clf_margin(i) = r.s(L.clf_row[i]);
  }
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const int m = class_k_count(cbfs[k]);  // with alpha1: one p̃ (> 0 is all it needs)
    const int off = L.cbf_p_offset[k];
    result.cbf_slack(k) = 0.0;
    for (int v : {L.slack_index[k], L.invariance_slack_index[k]})
      if (v >= 0) result.cbf_slack(k) = std::max(result.cbf_slack(k), r.x(v));
    if (!cbf_on[k]) {
      result.p.segment(off, m).setConstant(kNaN);
      result.cbf_real_negative_roots[k] = 0;
      result.cbf_margin(k) = kNaN;
      continue;
    }
    for (int j = 0; j < m; ++j) result.p(off + j) = opt ? r.x(L.p_offset + off + j) : p_fixed[k](j);
    result.cbf_real_negative_roots[k] =
        detail::real_negative_roots(result.p.data() + off, m) ? 1 : 0;
    result.cbf_margin(k) = r.s(L.cbf_row[k]);
  }
  last_u = result.u;
}

}  // namespace hoclbf::control
