// Helpers for the conic tests: dense → sparse problem construction and independent checks of
// optimality / certificates computed from the problem data (not from solver internals).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::conic::test {

inline SparseMatrix sparse_upper(const Eigen::MatrixXd& P) {
  SparseMatrix S = P.triangularView<Eigen::Upper>().toDenseMatrix().sparseView();
  S.makeCompressed();
  return S;
}

inline SparseMatrix sparse(const Eigen::MatrixXd& A) {
  SparseMatrix S = A.sparseView();
  S.makeCompressed();
  return S;
}

inline Problem make_problem(const Eigen::MatrixXd& P, const Eigen::VectorXd& q,
                            const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                            std::vector<Cone> cones) {
  Problem p;
  p.P = sparse_upper(P);
  p.q = q;
  p.A = sparse(A);
  p.b = b;
  p.cones = std::move(cones);
  return p;
}

/// Full symmetric P from the stored upper triangle.
inline Eigen::MatrixXd full_P(const Problem& p) {
  Eigen::MatrixXd U = Eigen::MatrixXd(p.P);
  Eigen::MatrixXd F = U + U.transpose();
  F.diagonal() = U.diagonal();
  return F;
}

/// Distance of v's block outside its cone (≤ 0 inside): max over blocks of the violation.
/// dual = true checks K* (zero cone → free).
inline double cone_violation(const Problem& p, const Eigen::VectorXd& v, bool dual) {
  double worst = 0.0;
  int off = 0;
  for (const Cone& c : p.cones) {
    if (c.type == ConeType::Zero) {
      if (!dual)
        for (int i = off; i < off + c.dim; ++i) worst = std::max(worst, std::abs(v[i]));
    } else if (c.type == ConeType::Nonnegative) {
      for (int i = off; i < off + c.dim; ++i) worst = std::max(worst, -v[i]);
    } else {
      const double t = v[off];
      const double u = v.segment(off + 1, c.dim - 1).norm();
      worst = std::max(worst, u - t);
    }
    off += c.dim;
  }
  return worst;
}

struct KktErrors {
  double primal, dual, gap, s_cone, z_cone, complementarity;
};

/// Independent optimality measures of (x, s, z) for the problem data.
inline KktErrors kkt_errors(const Problem& p, const Result& r) {
  const Eigen::MatrixXd P = full_P(p);
  const Eigen::MatrixXd A = Eigen::MatrixXd(p.A);
  KktErrors e{};
  e.primal = (A * r.x + r.s - p.b).lpNorm<Eigen::Infinity>();
  e.dual = (P * r.x + A.transpose() * r.z + p.q).lpNorm<Eigen::Infinity>();
  const double pc = 0.5 * r.x.dot(P * r.x) + p.q.dot(r.x);
  const double dc = -0.5 * r.x.dot(P * r.x) - p.b.dot(r.z);
  e.gap = std::abs(pc - dc);
  e.s_cone = cone_violation(p, r.s, false);
  e.z_cone = cone_violation(p, r.z, true);
  e.complementarity = std::abs(r.s.dot(r.z));
  return e;
}

}  // namespace hoclbf::conic::test
