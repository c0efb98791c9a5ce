#include "equilibration.hpp"

#include <algorithm>
#include <cmath>

namespace hoclbf::conic::detail {

namespace {
// A norm below min_scaling means an (almost) empty row/column: leave it unscaled rather than
// blow it up; above max_scaling clip.
double limit(double v, double lo, double hi) noexcept {
  if (v < lo) return 1.0;
  return std::min(v, hi);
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
  if (!st.equilibrate) return;

  const int* Pp = Ps.outerIndexPtr();
  const int* Pi = Ps.innerIndexPtr();
  double* Pv = Ps.valuePtr();
  const int* Ap = As.outerIndexPtr();
  const int* Ai = As.innerIndexPtr();
  double* Av = As.valuePtr();
  const double lo = st.equilibrate_min_scaling, hi = st.equilibrate_max_scaling;

  for (int it = 0; it < st.equilibrate_max_iter; ++it) {
    // ∞-norms of the columns of the symmetric KKT matrix [P Aᵀ; A 0]; a column's own maximum is
    // kept in a register, the symmetric / row maxima are scattered.
    double* __restrict dmax = dwork_.data();
    double* __restrict emax = ework_.data();
    for (int j = 0; j < n; ++j) dmax[j] = 0.0;
    for (int i = 0; i < m; ++i) emax[i] = 0.0;
    for (int j = 0, kp = 0, ka = 0; j < n; ++j) {
      double col = dmax[j];
      for (const int e = Pp[j + 1]; kp < e; ++kp) {
        const double a = std::abs(Pv[kp]);
        col = std::max(col, a);
        const int i = Pi[kp];
        if (i != j) dmax[i] = std::max(dmax[i], a);
      }
      for (const int e = Ap[j + 1]; ka < e; ++ka) {
        const double a = std::abs(Av[ka]);
        col = std::max(col, a);
        emax[Ai[ka]] = std::max(emax[Ai[ka]], a);
      }
      dmax[j] = col;
    }
    for (int j = 0; j < n; ++j) {
      const double target = std::clamp(D[j] / std::sqrt(limit(dwork_[j], lo, hi)), lo, hi);
      dwork_[j] = target / D[j];
      D[j] = target;
    }
    for (int i = 0; i < m; ++i) ework_[i] = 1.0 / std::sqrt(limit(ework_[i], lo, hi));
    // A second-order cone only survives a scaling that is a multiple of the identity on its
    // block: use the block mean.
    for (int k = 0; k < layout.num_soc; ++k) {
      const int r0 = layout.soc_row[k], d = layout.soc_dim[k];
      double mean = 0.0;
      for (int i = r0; i < r0 + d; ++i) mean += ework_[i];
      mean /= d;
      for (int i = r0; i < r0 + d; ++i) ework_[i] = mean;
    }
    for (int i = 0; i < m; ++i) {
      const double target = std::clamp(E[i] * ework_[i], lo, hi);
      ework_[i] = target / E[i];
      E[i] = target;
    }
    for (int j = 0; j < n; ++j) {
      for (int k = Pp[j]; k < Pp[j + 1]; ++k) Pv[k] *= dwork_[Pi[k]] * dwork_[j];
      for (int k = Ap[j]; k < Ap[j + 1]; ++k) Av[k] *= ework_[Ai[k]] * dwork_[j];
    }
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
