// hoclbf::conic against CVXOPT on the reference suite written by
// tools/gen/cvxopt_reference.py (a CTest fixture). For every file: status Solved, objective
// equal to CVXOPT's to 1e-6 relative, and primal/dual feasibility and complementarity
// checked here from x, s, z and the problem data, independently of the solver's own report.
//
// File names are p<index>_<kind>_n<n>_m<m>_<backend>.json (ex_<stem>_... for the examples):
// kind is lp, qp or socp and backend the one Settings::Backend::Automatic should pick; one
// test per (kind, backend) keeps each test a single behaviour and tells at a glance which
// backend fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "hoclbf/conic/solver.hpp"
#include "hoclbf/io/conic_json.hpp"

namespace {

namespace fs = std::filesystem;
using hoclbf::conic::Backend;
using hoclbf::conic::ConeType;
using hoclbf::conic::Problem;
using hoclbf::conic::Result;
using hoclbf::conic::Status;

constexpr double kObjectiveTol = 1e-6;  // |a - b| <= tol * max(1, |b|)
// Residual tolerances, relative to the size of the terms that make up each residual. The
// solver stops at 1e-8 (Settings::tol_feas); 1e-6 leaves room for its scaling choices while
// still catching a wrong sign or a dropped block.
constexpr double kFeasTol = 1e-6;

fs::path reference_dir() {
  if (const char* env = std::getenv("HOCLBF_CVXOPT_REFERENCE_DIR")) return env;
  return HOCLBF_CVXOPT_REFERENCE_DIR;
}

std::vector<fs::path> reference_files(const std::string& kind, const std::string& backend) {
  std::vector<fs::path> out;
  if (!fs::is_directory(reference_dir())) return out;
  for (const auto& entry : fs::directory_iterator(reference_dir())) {
    const std::string name = entry.path().filename().string();
    if (name == "manifest.json" || entry.path().extension() != ".json") continue;
    if (name.find("_" + kind + "_") == std::string::npos) continue;
    if (name.size() < backend.size() + 6 ||
        name.compare(name.size() - backend.size() - 5, backend.size() + 5, backend + ".json") !=
            0) {
      continue;
    }
    out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

double inf_norm(const Eigen::VectorXd& v) {
  return v.size() ? v.lpNorm<Eigen::Infinity>() : 0.0;
}

/// ½xᵀPx + qᵀx from the upper triangle, written out so it does not reuse solver code.
double objective_of(const Problem& p, const Eigen::VectorXd& x) {
  double quad = 0.0;
  for (int j = 0; j < p.P.outerSize(); ++j) {
    for (hoclbf::conic::SparseMatrix::InnerIterator it(p.P, j); it; ++it) {
      const double term = it.value() * x[it.row()] * x[it.col()];
      quad += it.row() == it.col() ? term : 2.0 * term;
    }
  }
  return 0.5 * quad + p.q.dot(x);
}

/// P x with P symmetric, given its upper triangle.
Eigen::VectorXd symmetric_times(const Problem& p, const Eigen::VectorXd& x) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(x.size());
  for (int j = 0; j < p.P.outerSize(); ++j) {
    for (hoclbf::conic::SparseMatrix::InnerIterator it(p.P, j); it; ++it) {
      y[it.row()] += it.value() * x[it.col()];
      if (it.row() != it.col()) y[it.col()] += it.value() * x[it.row()];
    }
  }
  return y;
}

/// Everything wrong with one solution, empty when it is right.
std::string check_solution(const hoclbf::io::ConicProblemFile& file, const Result& r) {
  std::ostringstream err;
  const Problem& p = file.problem;
  const auto n = p.q.size(), m = p.b.size();
  if (r.status != Status::Solved) {
    err << " status " << hoclbf::conic::to_string(r.status) << " (" << r.message << ")";
    return err.str();
  }
  if (r.x.size() != n || r.s.size() != m || r.z.size() != m) {
    err << " x/s/z sizes " << r.x.size() << "/" << r.s.size() << "/" << r.z.size();
    return err.str();
  }
  const double ref = file.reference->objective;
  const double scale = std::max(1.0, std::abs(ref));
  const double obj_x = objective_of(p, r.x);
  if (!(std::abs(obj_x - ref) <= kObjectiveTol * scale)) {
    err << " objective at x " << obj_x << " vs CVXOPT " << ref;
  }
  if (!(std::abs(r.objective - ref) <= kObjectiveTol * scale)) {
    err << " reported objective " << r.objective << " vs CVXOPT " << ref;
  }
  // Primal: A x + s = b.
  const Eigen::VectorXd Ax = p.A * r.x;
  const double pres = inf_norm(Ax + r.s - p.b);
  const double pscale = 1.0 + std::max({inf_norm(Ax), inf_norm(r.s), inf_norm(p.b)});
  if (!(pres <= kFeasTol * pscale))
    err << " primal residual " << pres << " (scale " << pscale << ")";
  // Dual: P x + q + Aᵀ z = 0.
  const Eigen::VectorXd Px = symmetric_times(p, r.x);
  const Eigen::VectorXd Atz = p.A.transpose() * r.z;
  const double dres = inf_norm(Px + p.q + Atz);
  const double dscale = 1.0 + std::max({inf_norm(Px), inf_norm(p.q), inf_norm(Atz)});
  if (!(dres <= kFeasTol * dscale)) err << " dual residual " << dres << " (scale " << dscale << ")";
  // Cones: s ∈ K, z ∈ K* (zero cone: s = 0, z free; orthant and SOC are self-dual).
  const double s_tol = kFeasTol * (1.0 + inf_norm(r.s));
  const double z_tol = kFeasTol * (1.0 + inf_norm(r.z));
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < p.cones.size(); ++k) {
    const auto& c = p.cones[k];
    const auto s = r.s.segment(row, c.dim);
    const auto z = r.z.segment(row, c.dim);
    switch (c.type) {
      case ConeType::Zero:
        if (!(s.lpNorm<Eigen::Infinity>() <= s_tol)) err << " cone " << k << ": s not 0";
        break;
      case ConeType::Nonnegative:
        if (!(s.minCoeff() >= -s_tol)) err << " cone " << k << ": s < 0";
        if (!(z.minCoeff() >= -z_tol)) err << " cone " << k << ": z < 0";
        break;
      case ConeType::SecondOrder: {
        const double s_in = s[0] - s.tail(c.dim - 1).norm();
        const double z_in = z[0] - z.tail(c.dim - 1).norm();
        if (!(s_in >= -s_tol)) err << " cone " << k << ": s outside SOC by " << -s_in;
        if (!(z_in >= -z_tol)) err << " cone " << k << ": z outside SOC by " << -z_in;
        break;
      }
    }
    row += c.dim;
  }
  // Complementarity: sᵀz is the duality gap of a primal-dual feasible pair.
  const double sz = r.s.dot(r.z);
  if (!(std::abs(sz) <= kObjectiveTol * scale)) err << " s'z = " << sz;
  return err.str();
}

/// Solves every file of one kind and backend; reports each failing file with the backend
/// that was actually used.
void check_group(const std::string& kind, const std::string& backend) {
  const auto files = reference_files(kind, backend);
  ASSERT_FALSE(files.empty()) << "no *_" << kind << "_*_" << backend << ".json files in "
                              << reference_dir() << " (did reference.cvxopt_generate run?)";
  const Backend expected = backend == "dense" ? Backend::Dense : Backend::Sparse;
  std::vector<std::string> failures;
  for (const auto& path : files) {
    std::string problem;
    try {
      const auto file = hoclbf::io::read_conic_problem(path);
      if (!file.reference) {
        failures.push_back(path.filename().string() + ": no reference block");
        continue;
      }
      hoclbf::conic::Settings settings = file.settings;
      settings.backend = Backend::Automatic;
      hoclbf::conic::Solver solver;
      solver.setup(file.problem, settings);
      const Result& r = solver.solve();
      problem = check_solution(file, r);
      if (r.backend_used != expected) {
        problem += " Automatic picked " + std::string(hoclbf::io::backend_name(r.backend_used));
      }
      if (!problem.empty()) {
        failures.push_back(path.filename().string() + " [backend " +
                           std::string(hoclbf::io::backend_name(r.backend_used)) + ", " +
                           std::to_string(r.iterations) + " it]:" + problem);
      }
    } catch (const std::exception& e) {
      failures.push_back(path.filename().string() + ": exception: " + e.what());
    }
  }
  std::ostringstream report;
  for (std::size_t i = 0; i < failures.size() && i < 25; ++i) report << "\n  " << failures[i];
  if (failures.size() > 25) report << "\n  ... and " << failures.size() - 25 << " more";
  EXPECT_EQ(failures.size(), 0u) << failures.size() << " of " << files.size() << " " << kind
                                 << " problems on the " << backend
                                 << " backend disagree with CVXOPT:" << report.str();
}

TEST(CvxoptReference, SuiteHoldsTheGeneratedProblems) {
  std::size_t random = 0;
  if (fs::is_directory(reference_dir())) {
    for (const auto& entry : fs::directory_iterator(reference_dir())) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("p", 0) == 0 && entry.path().extension() == ".json") ++random;
    }
  }
  EXPECT_GE(random, static_cast<std::size_t>(HOCLBF_CVXOPT_REFERENCE_MIN)) << reference_dir();
}

TEST(CvxoptReference, LinearProgramsOnDenseBackendMatchCvxopt) {
  check_group("lp", "dense");
}
TEST(CvxoptReference, QuadraticProgramsOnDenseBackendMatchCvxopt) {
  check_group("qp", "dense");
}
TEST(CvxoptReference, ConicProgramsOnDenseBackendMatchCvxopt) {
  check_group("socp", "dense");
}
TEST(CvxoptReference, LinearProgramsOnSparseBackendMatchCvxopt) {
  check_group("lp", "sparse");
}
TEST(CvxoptReference, QuadraticProgramsOnSparseBackendMatchCvxopt) {
  check_group("qp", "sparse");
}
TEST(CvxoptReference, ConicProgramsOnSparseBackendMatchCvxopt) {
  check_group("socp", "sparse");
}

}  // namespace
