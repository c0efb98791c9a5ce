#include "equilibration.hpp"

#include "multiversion.hpp"

#include <algorithm>
#include <cmath>

namespace hoclbf::conic::detail {

namespace {
// A norm below min_scaling means an (almost) empty row/column: leave it unscaled rather than
// blow it up; above max_scaling clip. Written as selects, like clamp_to, so that the Ruiz loops
// below have no branch per element and vectorise (as scalar code their square roots and
// divisions dominate the equilibration).
double limit(double v, double lo, double hi) noexcept {
  const double c = hi < v ? hi : v;
  return v < lo ? 1.0 : c;
}

// std::clamp for lo ≤ hi, as selects.
double clamp_to(double v, double lo, double hi) noexcept {
  const double t = v < lo ? lo : v;
  return hi < t ? hi : t;
}

// D ← clamp(D/√limit(norm)), dwork ← D_new/D_old (dwork holds the column norms on entry).
HOCLBF_CONIC_MULTIVERSION void column_step(int n, double* __restrict D, double* __restrict dwork,
                                           double lo, double hi) noexcept {
  for (int j = 0; j < n; ++j) dwork[j] = limit(dwork[j], lo, hi);
  for (int j = 0; j < n; ++j) {
    const double target = clamp_to(D[j] / std::sqrt(dwork[j]), lo, hi);
    dwork[j] = target / D[j];
    D[j] = target;
  }
}

// ework ← 1/√limit(norm) (ework holds the row norms on entry).
HOCLBF_CONIC_MULTIVERSION void row_inv_sqrt(int m, double* __restrict ework, double lo,
                                            double hi) noexcept {
  for (int i = 0; i < m; ++i) ework[i] = limit(ework[i], lo, hi);
  for (int i = 0; i < m; ++i) ework[i] = 1.0 / std::sqrt(ework[i]);
}

// E ← clamp(E·ework), ework ← E_new/E_old.
HOCLBF_CONIC_MULTIVERSION void row_step(int m, double* __restrict E, double* __restrict ework,
                                        double lo, double hi) noexcept {
  for (int i = 0; i < m; ++i) {
    const double target = clamp_to(E[i] * ework[i], lo, hi);
    ework[i] = target / E[i];
    E[i] = target;
  }
}
}  // namespace

void Equilibration::setup(const Problem& problem, const ConeLayout& layout) {
  Ps = problem.P;
  Ps.makeCompressed();
  As = problem.A;
  As.makeCompressed();
  qs = problem.q;
  bs = problem.b;
  D.setOnes(problem.q.size());
  E.setOnes(layout.m);
  Dinv.setOnes(problem.q.size());
  Einv.setOnes(layout.m);
  dwork_.setZero(problem.q.size());
  ework_.setZero(layout.m);
  const int m = layout.m, nnz = static_cast<int>(As.nonZeros());
  row_ptr_.assign(m + 1, 0);
  for (int k = 0; k < nnz; ++k) ++row_ptr_[As.innerIndexPtr()[k] + 1];
  for (int i = 0; i < m; ++i) row_ptr_[i + 1] += row_ptr_[i];
  row_src_.assign(nnz, 0);
  row_col_.assign(nnz, 0);
  std::vector<int> fill(row_ptr_.begin(), row_ptr_.end() - 1);
  for (int j = 0; j < As.outerSize(); ++j)
    for (int k = As.outerIndexPtr()[j]; k < As.outerIndexPtr()[j + 1]; ++k) {
      const int pos = fill[As.innerIndexPtr()[k]]++;
      row_src_[pos] = k;
      row_col_[pos] = j;
    }
  a_rows_.setup(row_ptr_.data(), m);
  a_cols_.setup(As.outerIndexPtr(), static_cast<int>(As.outerSize()));
  a_col_.assign(nnz, 0);
  for (int j = 0; j < As.outerSize(); ++j)
    for (int k = As.outerIndexPtr()[j]; k < As.outerIndexPtr()[j + 1]; ++k) a_col_[k] = j;
  p_col_.assign(Ps.nonZeros(), 0);
  for (int j = 0; j < Ps.outerSize(); ++j)
    for (int k = Ps.outerIndexPtr()[j]; k < Ps.outerIndexPtr()[j + 1]; ++k) p_col_[k] = j;
  p_diagonal_ = is_diagonal(Ps);
}

void Equilibration::compute(const Problem& problem, const ConeLayout& layout,
                            const Settings& st) noexcept {
  const int n = static_cast<int>(qs.size()), m = static_cast<int>(bs.size());
  std::copy(problem.P.valuePtr(), problem.P.valuePtr() + Ps.nonZeros(), Ps.valuePtr());
  std::copy(problem.A.valuePtr(), problem.A.valuePtr() + As.nonZeros(), As.valuePtr());
  for (int j = 0; j < n; ++j) qs[j] = problem.q[j];
  for (int i = 0; i < m; ++i) bs[i] = problem.b[i];
  q_norm = n ? qs.cwiseAbs().maxCoeff() : 0.0;
  b_norm = m ? bs.cwiseAbs().maxCoeff() : 0.0;
  D.setOnes();
  E.setOnes();
  Dinv.setOnes();
  Einv.setOnes();
  cost_scale = 1.0;
  passes = 0;
  if (!st.equilibrate) return;

  const int* Pp = Ps.outerIndexPtr();
  const int* Pi = Ps.innerIndexPtr();
  double* Pv = Ps.valuePtr();
  const int* Ai = As.innerIndexPtr();
  double* Av = As.valuePtr();
  const int* __restrict rs = row_src_.data();
  const int nnz_p = static_cast<int>(Ps.nonZeros()), nnz_a = static_cast<int>(As.nonZeros());
  const double lo = st.equilibrate_min_scaling, hi = st.equilibrate_max_scaling;

  for (int it = 0; it < st.equilibrate_max_iter; ++it) {
    // ∞-norms of the columns of the symmetric KKT matrix [P Aᵀ; A 0]: P's entries count for
    // their row and their column, then A's columns and rows are folded row by row (each
    // maximum in a register; a maximum does not depend on the order it is taken in).
    double* __restrict dmax = dwork_.data();
    double* __restrict emax = ework_.data();
    for (int j = 0; j < n; ++j) dmax[j] = 0.0;
    for (int k = 0; k < nnz_p; ++k) {
      const double a = std::abs(Pv[k]);
      dmax[p_col_[k]] = std::max(dmax[p_col_[k]], a);
      dmax[Pi[k]] = std::max(dmax[Pi[k]], a);
    }
    const auto max_abs = [](double acc, double a) { return std::max(acc, a); };
    a_cols_.fold(
        dmax, [&](int j) { return dmax[j]; }, max_abs, [&](int k) { return std::abs(Av[k]); });
    a_rows_.fold(
        emax, [](int) { return 0.0; }, max_abs, [&](int p) { return std::abs(Av[rs[p]]); });
    column_step(n, D.data(), dmax, lo, hi);
    row_inv_sqrt(m, emax, lo, hi);
    // A second-order cone only survives a scaling that is a multiple of the identity on its
    // block: use the block mean.
    for (int k = 0; k < layout.num_soc; ++k) {
      const int r0 = layout.soc_row[k], d = layout.soc_dim[k];
      double mean = 0.0;
      for (int i = r0; i < r0 + d; ++i) mean += ework_[i];
      mean /= d;
      for (int i = r0; i < r0 + d; ++i) ework_[i] = mean;
    }
    row_step(m, E.data(), emax, lo, hi);
    for (int k = 0; k < nnz_p; ++k) Pv[k] *= dwork_[Pi[k]] * dwork_[p_col_[k]];
    for (int k = 0; k < nnz_a; ++k) Av[k] *= ework_[Ai[k]] * dwork_[a_col_[k]];
    ++passes;
    // Converged: this pass moved no scale by a factor outside [1 − tol, 1 + tol]. The clips and
    // the SOC block means keep Ruiz from reaching all-unit norms, so without this test every
    // solve would run all equilibrate_max_iter passes, though after the first few they barely
    // change the conditioning (docs/conic.md §Equilibration).
    double change = 0.0;
    for (int j = 0; j < n; ++j) change = std::max(change, std::abs(dwork_[j] - 1.0));
    for (int i = 0; i < m; ++i) change = std::max(change, std::abs(ework_[i] - 1.0));
    if (change < st.equilibrate_tolerance) break;
  }

  // Cost scaling: c = 1 / max(mean column ∞-norm of P̂, ‖D q‖∞).
  for (int j = 0; j < n; ++j) qs[j] *= D[j];
  dwork_.setZero();
  for (int j = 0; j < n; ++j)
    for (int k = Pp[j]; k < Pp[j + 1]; ++k) {
      const double a = std::abs(Pv[k]);
      dwork_[j] = std::max(dwork_[j], a);
      dwork_[Pi[k]] = std::max(dwork_[Pi[k]], a);
    }
  const double mean_p = n ? dwork_.sum() / n : 0.0;
  const double qn = n ? qs.cwiseAbs().maxCoeff() : 0.0;
  const double scale = limit(std::max(mean_p, qn), lo, hi);
  cost_scale = 1.0 / scale;
  for (int k = 0; k < Ps.nonZeros(); ++k) Pv[k] *= cost_scale;
  for (int j = 0; j < n; ++j) qs[j] *= cost_scale;
  for (int i = 0; i < m; ++i) bs[i] *= E[i];
  for (int j = 0; j < n; ++j) Dinv[j] = 1.0 / D[j];
  for (int i = 0; i < m; ++i) Einv[i] = 1.0 / E[i];
}

}  // namespace hoclbf::conic::detail
