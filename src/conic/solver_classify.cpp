// Classification of stalled solves (docs/conic.md §Certificates): when the iteration ends without
// an answer, two certificates that the data alone decide are tried before the reduced-accuracy
// tests.
//
//  * Inconsistent equality rows. b_eq ∉ range(A_eq) exactly when the least-squares residual
//    r = b_eq − A_eq x_ls is nonzero; then y = −r on those rows (0 elsewhere) has A_eqᵀy = 0 and
//    bᵀy = −‖r‖² < 0: a Farkas certificate (z ∈ K*, the zero cone's dual is free).
//  * A line of unbounded cost. q ∉ range([P Aᵀ]) exactly when some d has Pd = 0, Ad = 0 (every
//    row), qᵀd < 0; d = −(q − [P Aᵀ]w_ls), the least-squares residual, has qᵀd = −‖d‖². Along
//    such a d the KKT matrix is singular with an inconsistent right-hand side, so the iteration
//    stalls at once. d certifies dual infeasibility.
//
// A dual infeasibility certificate (a line, or a ray the iteration found) does not say whether
// the problem is feasible. Primal infeasibility wins, the usual convention (unbounded means
// feasible with no finite optimum): the feasibility problem — the same rows with q = 0, whose
// objective ½xᵀPx is bounded below — is solved, and its primal infeasibility certificate
// (A and b unchanged) becomes the answer; when it is solved the problem is unbounded, otherwise
// the dual certificate stands with primal feasibility undecided.
//
// Both least-squares residuals come from a Householder QR with column pivoting of the scaled data
// (P̂, Â, q̂, b̂), in a dense workspace allocated at setup for problems up to kClassifyMaxEntries
// matrix entries; above that only structurally empty rows and columns are found. Each candidate
// is verified with the certificate tests of solver_termination.cpp before it is reported.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "solver_impl.hpp"

namespace hoclbf::conic {

namespace {

// The dense workspace's size limit: 2^18 doubles (2 MiB) keeps the one-off QR of a stalled solve
// below about 0.3 s and the per-solver memory small.
constexpr long kClassifyMaxEntries = 1L << 18;
// Rank decision of the pivoted QR: a column whose remaining norm is below this times the largest
// initial column norm counts as dependent. On equilibrated data exact dependencies leave ~1e-15;
// a looser value only proposes candidates that then fail the certificate tests.
constexpr double kRankTolerance = 1e-10;

// Householder QR with column pivoting of the rows×cols column-major B (overwritten), applied to c:
// on return c holds c − Πc, Π the orthogonal projection onto the span of the pivot columns chosen
// before every remaining column's norm fell below tol·(largest initial column norm).
// norms: cols entries, beta: min(rows, cols) entries. Allocation-free.
void ls_residual(double* B, int rows, int cols, double* c, double* norms, double* beta,
                 double tol) noexcept {
  double max0 = 0.0;
  for (int j = 0; j < cols; ++j) {
    double s = 0.0;
    for (int i = 0; i < rows; ++i)
      s += B[i + static_cast<long>(j) * rows] * B[i + static_cast<long>(j) * rows];
    max0 = std::max(max0, s);
  }
  max0 = std::sqrt(max0);
  const int kmax = std::min(rows, cols);
  int rank = 0;
  for (int k = 0; k < kmax && max0 > 0.0; ++k) {
    int p = -1;
    double best = 0.0;
    for (int j = k; j < cols; ++j) {
      const double* col = B + static_cast<long>(j) * rows;
      double s = 0.0;
      for (int i = k; i < rows; ++i) s += col[i] * col[i];
      norms[j] = s;
      if (s > best) {
        best = s;
        p = j;
      }
    }
    if (p < 0 || !(std::sqrt(best) > tol * max0)) break;
    double* ck = B + static_cast<long>(k) * rows;
    if (p != k) {
      double* cp = B + static_cast<long>(p) * rows;
      for (int i = k; i < rows; ++i) std::swap(ck[i], cp[i]);
    }
    // Reflector I − β v vᵀ mapping ck[k:] to (α, 0, …), α = −sign(ck[k])‖ck[k:]‖; v overwrites
    // ck[k:].
    const double nrm = std::sqrt(best);
    const double alpha = ck[k] >= 0.0 ? -nrm : nrm;
    beta[k] = 1.0 / (best + std::abs(ck[k]) * nrm);
    ck[k] -= alpha;
    for (int j = k + 1; j < cols; ++j) {
      double* cj = B + static_cast<long>(j) * rows;
      double w = 0.0;
      for (int i = k; i < rows; ++i) w += ck[i] * cj[i];
      w *= beta[k];
      for (int i = k; i < rows; ++i) cj[i] -= w * ck[i];
    }
    double w = 0.0;
    for (int i = k; i < rows; ++i) w += ck[i] * c[i];
    w *= beta[k];
    for (int i = k; i < rows; ++i) c[i] -= w * ck[i];
    rank = k + 1;
  }
  // c now holds Qᵀc: drop its part in the span of the first `rank` columns of Q, map back.
  for (int i = 0; i < rank; ++i) c[i] = 0.0;
  for (int k = rank - 1; k >= 0; --k) {
    const double* ck = B + static_cast<long>(k) * rows;
    double w = 0.0;
    for (int i = k; i < rows; ++i) w += ck[i] * c[i];
    w *= beta[k];
    for (int i = k; i < rows; ++i) c[i] -= w * ck[i];
  }
}

constexpr std::string_view kMsgEquality =
    "the equality (zero-cone) rows are inconsistent: z on them (their least-squares residual) "
    "certifies it";
constexpr std::string_view kMsgLine =
    "dual infeasible along a line (Px = 0, Ax = 0, qᵀx = −1); primal feasibility undecided";
constexpr std::string_view kMsgRay =
    "dual infeasible (Px = 0, −Ax ∈ K, qᵀx = −1); primal feasibility undecided";
constexpr std::string_view kMsgUnboundedLine =
    "unbounded: feasible, and x is a line of unbounded cost (Px = 0, Ax = 0, qᵀx = −1)";
constexpr std::string_view kMsgUnboundedRay =
    "unbounded: feasible, and x is a direction of unbounded cost (Px = 0, −Ax ∈ K, qᵀx = −1)";
constexpr std::string_view kMsgPrimalAndDual =
    "primal infeasible; the problem is dual infeasible too (a direction of unbounded cost)";

}  // namespace

void Solver::Impl::allocate_classification() {
  m_eq = 0;
  eq_pos.assign(static_cast<std::size_t>(m), -1);
  for (std::size_t c = 0; c < layout.cones.size(); ++c) {
    if (layout.cones[c].type != ConeType::Zero) continue;
    for (int i = layout.offsets[c]; i < layout.offsets[c] + layout.cones[c].dim; ++i)
      eq_pos[static_cast<std::size_t>(i)] = m_eq++;
  }
  const long line_entries = static_cast<long>(n) * (n + m);
  const long eq_entries = static_cast<long>(m_eq) * n;
  classify_dense = line_entries <= kClassifyMaxEntries && eq_entries <= kClassifyMaxEntries;
  if (classify_dense) {
    cls_B.setZero(std::max(line_entries, eq_entries));
    cls_c.setZero(std::max(n, m_eq));
    cls_norms.setZero(n + m);
    cls_beta.setZero(std::max(1, n));
  }
  cls_d.setZero(n);
  cls_qs.setZero(n);
  cls_saved.x.setZero(n);
  cls_saved.s.setZero(m);
  cls_saved.z.setZero(m);
  P_diag_pos.clear();
  const SparseMatrix& P = prob.P;
  for (int j = 0; j < P.outerSize(); ++j)
    for (int k = P.outerIndexPtr()[j]; k < P.outerIndexPtr()[j + 1]; ++k)
      if (P.innerIndexPtr()[k] == j) P_diag_pos.push_back(k);
}

// The line certificate cls_d (scaled d̂, d = D d̂) as the Result: x = d/(−qᵀd), s = 0, z NaN.
void Solver::Impl::write_line_certificate(Status status) noexcept {
  Result& r = result;
  r.status = status;
  double qd = 0.0;
  for (int j = 0; j < n; ++j) qd += eq.qs[j] * cls_d[j];
  const double f = eq.cost_scale / -qd;  // qᵀd = q̂ᵀd̂ / c
  for (int j = 0; j < n; ++j) r.x[j] = eq.D[j] * cls_d[j] * f;
  r.s.setZero();
  r.z.setConstant(std::numeric_limits<double>::quiet_NaN());
  r.objective = r.dual_objective = std::numeric_limits<double>::quiet_NaN();
  r.primal_residual = r.dual_residual = r.gap = std::numeric_limits<double>::quiet_NaN();
}

// Called by run() (not on the time limit, not in the feasibility solve itself).
bool Solver::Impl::classify(bool dual_found) noexcept {
  const Settings& st = settings;
  const SparseMatrix& A = eq.As;
  const SparseMatrix& P = eq.Ps;
  const int* Ap = A.outerIndexPtr();
  const int* Ai = A.innerIndexPtr();
  const double* Av = A.valuePtr();

  // Inconsistent equality rows: the candidate ŷ = −(b̂_eq − Â_eq x_ls) into t3.
  if (m_eq > 0) {
    for (int i = 0; i < m; ++i) t3[i] = 0.0;
    if (classify_dense) {
      double* B = cls_B.data();
      for (long k = 0; k < static_cast<long>(m_eq) * n; ++k) B[k] = 0.0;
      for (int j = 0; j < n; ++j)
        for (int k = Ap[j]; k < Ap[j + 1]; ++k)
          if (const int e = eq_pos[static_cast<std::size_t>(Ai[k])]; e >= 0)
            B[e + static_cast<long>(j) * m_eq] = Av[k];
      for (int i = 0; i < m; ++i)
        if (const int e = eq_pos[static_cast<std::size_t>(i)]; e >= 0) cls_c[e] = eq.bs[i];
      ls_residual(B, m_eq, n, cls_c.data(), cls_norms.data(), cls_beta.data(), kRankTolerance);
      for (int i = 0; i < m; ++i)
        if (const int e = eq_pos[static_cast<std::size_t>(i)]; e >= 0) t3[i] = -cls_c[e];
    } else {
      // Structural only: an equality row with no nonzero entry and b̂_i ≠ 0.
      for (int i = 0; i < m; ++i) t1[i] = 0.0;
      for (int k = 0; k < Ap[n]; ++k)
        if (Av[k] != 0.0) t1[Ai[k]] = 1.0;
      for (int i = 0; i < m; ++i)
        if (eq_pos[static_cast<std::size_t>(i)] >= 0 && t1[i] == 0.0) t3[i] = -eq.bs[i];
    }
    const Status status = certify_zero_rows();
    if (status != Status::Unsolved) {
      write_result(status);
      result.message = dual_found ? kMsgPrimalAndDual : kMsgEquality;
      return true;
    }
  }

  bool line = false;
  if (!dual_found) {
    // A line: d̂ = −(q̂ − [P̂ Âᵀ] w_ls) into cls_d.
    const int* Pp = P.outerIndexPtr();
    const int* Pi = P.innerIndexPtr();
    const double* Pv = P.valuePtr();
    if (classify_dense) {
      double* B = cls_B.data();
      const long rows = n;
      for (long k = 0; k < rows * (n + m); ++k) B[k] = 0.0;
      for (int j = 0; j < n; ++j)
        for (int k = Pp[j]; k < Pp[j + 1]; ++k) {
          B[Pi[k] + j * rows] = Pv[k];
          B[j + Pi[k] * rows] = Pv[k];
        }
      for (int j = 0; j < n; ++j)
        for (int k = Ap[j]; k < Ap[j + 1]; ++k) B[j + (n + Ai[k]) * rows] = Av[k];
      for (int j = 0; j < n; ++j) cls_c[j] = eq.qs[j];
      ls_residual(B, n, n + m, cls_c.data(), cls_norms.data(), cls_beta.data(), kRankTolerance);
      for (int j = 0; j < n; ++j) cls_d[j] = -cls_c[j];
    } else {
      // Structural only: a variable in no row of P and A.
      for (int j = 0; j < n; ++j) v_n[j] = 0.0;
      for (int j = 0; j < n; ++j) {
        for (int k = Pp[j]; k < Pp[j + 1]; ++k)
          if (Pv[k] != 0.0) v_n[j] = v_n[Pi[k]] = 1.0;
        for (int k = Ap[j]; k < Ap[j + 1]; ++k)
          if (Av[k] != 0.0) v_n[j] = 1.0;
      }
      for (int j = 0; j < n; ++j) cls_d[j] = v_n[j] == 0.0 ? -eq.qs[j] : 0.0;
    }
    // Verified in unscaled terms with s = 0 (test_dual_infeasible's criteria): d = D d̂,
    // qᵀd = q̂ᵀd̂/c, Pd = D⁻¹P̂d̂/c, Ad = E⁻¹Âd̂.
    double qd = 0.0, dn = 0.0, pdn = 0.0, adn = 0.0;
    for (int j = 0; j < n; ++j) {
      qd += eq.qs[j] * cls_d[j];
      dn = std::max(dn, std::abs(eq.D[j] * cls_d[j]));
      Pv_n[j] = 0.0;
    }
    for (int i = 0; i < m; ++i) t1[i] = 0.0;
    for (int j = 0; j < n; ++j) {
      for (int k = Pp[j]; k < Pp[j + 1]; ++k) {
        Pv_n[Pi[k]] += Pv[k] * cls_d[j];
        if (Pi[k] != j) Pv_n[j] += Pv[k] * cls_d[Pi[k]];
      }
      for (int k = Ap[j]; k < Ap[j + 1]; ++k) t1[Ai[k]] += Av[k] * cls_d[j];
    }
    for (int j = 0; j < n; ++j) pdn = std::max(pdn, std::abs(Pv_n[j] * eq.Dinv[j]));
    for (int i = 0; i < m; ++i) adn = std::max(adn, std::abs(t1[i] * eq.Einv[i]));
    const double c = eq.cost_scale;
    qd /= c;
    pdn /= c;
    if (!std::isfinite(qd) || !std::isfinite(pdn) || !std::isfinite(adn)) return false;
    const auto certifies = [&](double abs_tol, double rel_tol) {
      return qd < -abs_tol * std::max(dn, 1e-300) && std::max(pdn, adn) <= -rel_tol * qd;
    };
    if (certifies(st.tol_infeas_abs, st.tol_infeas_rel)) {
      write_line_certificate(Status::DualInfeasible);
    } else if (certifies(st.reduced_tol_infeas_abs, st.reduced_tol_infeas_rel)) {
      write_line_certificate(Status::AlmostDualInfeasible);
    } else {
      return false;
    }
    line = true;
  }

  // The Result holds a dual certificate: is the problem feasible? The feasibility problem, q̂ = 0.
  cls_saved = result;  // same sizes: no allocation
  const int iterations = result.iterations;
  for (int j = 0; j < n; ++j) {
    cls_qs[j] = eq.qs[j];
    eq.qs[j] = 0.0;
    neg_q[j] = 0.0;
  }
  if (st.verbose)
    std::printf("dual infeasible: solving the feasibility problem (q = 0) for the primal\n");
  in_rerun = true;
  run();
  in_rerun = false;
  for (int j = 0; j < n; ++j) {
    eq.qs[j] = cls_qs[j];
    neg_q[j] = -eq.qs[j];
  }
  const Status feasibility = result.status;
  const int total = iterations + result.iterations;
  if (is_infeasible(feasibility)) {
    result.message = kMsgPrimalAndDual;
  } else {
    const bool feasible = is_solved(feasibility);
    result = cls_saved;
    result.message =
        feasible ? (line ? kMsgUnboundedLine : kMsgUnboundedRay) : (line ? kMsgLine : kMsgRay);
  }
  result.iterations = total;
  return true;
}

}  // namespace hoclbf::conic
