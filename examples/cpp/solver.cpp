// The conic solver on its own: set up a small QP once, solve it, change q, solve again.
//
//   minimise ½‖x‖² + qᵀx   subject to   x₁ + x₂ = 1,  x ≥ 0
//
// i.e. the projection of −q onto the segment between (1, 0) and (0, 1), whose closed form is
// x₁ = clamp((1 − q₁ + q₂)/2, 0, 1), x₂ = 1 − x₁. The program exits 1 if the solver disagrees.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <hoclbf/conic/solver.hpp>

using namespace hoclbf::conic;

// Solves with the current data and compares with the closed form for this q.
bool solve_and_check(Solver& solver, double q1, double q2) {
  const Result& r = solver.solve();  // allocation-free, never throws
  const double x1 = std::clamp((1.0 - q1 + q2) / 2.0, 0.0, 1.0), x2 = 1.0 - x1;
  const std::string_view status = to_string(r.status);  // "solved", "primal_infeasible", …
  std::printf("q = (%5.2f, %5.2f): %.*s in %d iterations, x = (%.6f, %.6f), exact (%.6f, %.6f)\n",
              q1, q2, static_cast<int>(status.size()), status.data(), r.iterations, r.x(0), r.x(1),
              x1, x2);
  return r.status == Status::Solved && std::abs(r.x(0) - x1) < 1e-6 && std::abs(r.x(1) - x2) < 1e-6;
}

int main() {
  // Constraints are written Ax + s = b with s in a cone; blocks are laid out in row order.
  Problem prob;
  prob.P.resize(2, 2);  // upper triangle of P only; here the identity
  prob.P.insert(0, 0) = 1.0;
  prob.P.insert(1, 1) = 1.0;
  prob.q = Eigen::Vector2d(0.2, -0.4);
  prob.A.resize(3, 2);
  prob.A.insert(0, 0) = 1.0;  // row 0, zero cone:   x₁ + x₂ + s₀ = 1, s₀ = 0
  prob.A.insert(0, 1) = 1.0;
  prob.A.insert(1, 0) = -1.0;  // rows 1–2, orthant: −x + s = 0, s ≥ 0, i.e. x ≥ 0
  prob.A.insert(2, 1) = -1.0;
  prob.A.makeCompressed();
  prob.b = Eigen::Vector3d(1.0, 0.0, 0.0);
  prob.cones = {{ConeType::Zero, 1}, {ConeType::Nonnegative, 2}};

  Solver solver;
  solver.setup(prob);  // validates, allocates; throws InvalidProblem on bad data
  bool ok = solve_and_check(solver, 0.2, -0.4);  // interior optimum x = (0.2, 0.8)

  // New numbers, same sparsity pattern: update_* write them without allocating.
  const double q_new[] = {-1.0, 1.0};  // now x ≥ 0 is active: x = (1, 0)
  ok = solver.update_q(q_new) && ok;
  ok = solve_and_check(solver, q_new[0], q_new[1]) && ok;
  return ok ? 0 : 1;
}
