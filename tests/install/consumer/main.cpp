// A downstream program: maximise x1 + x2 subject to 0 ≤ x ≤ 1, through the installed package.
#include <cmath>
#include <hoclbf/conic/solver.hpp>
#include <iostream>

int main() {
  using namespace hoclbf::conic;
  Problem prob;
  prob.P.resize(2, 2);
  prob.q = Eigen::Vector2d(-1.0, -1.0);
  prob.A.resize(4, 2);
  prob.A.insert(0, 0) = 1.0;
  prob.A.insert(1, 1) = 1.0;
  prob.A.insert(2, 0) = -1.0;
  prob.A.insert(3, 1) = -1.0;
  prob.A.makeCompressed();
  prob.b = Eigen::Vector4d(1.0, 1.0, 0.0, 0.0);
  prob.cones = {{ConeType::Nonnegative, 4}};
  Solver solver;
  solver.setup(prob);
  const Result& r = solver.solve();
  std::cout << "x = " << std::round(r.x[0] * 1e6) / 1e6 << " " << std::round(r.x[1] * 1e6) / 1e6
            << ", status " << to_string(r.status) << "\n";
  return is_solved(r.status) ? 0 : 1;
}
