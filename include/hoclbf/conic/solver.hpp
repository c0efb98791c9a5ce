// hoclbf::conic — a primal–dual interior-point solver for convex conic programs
//
//   minimise ½xᵀPx + qᵀx   subject to   Ax + s = b,  s ∈ K,
//
// K a product of the zero cone (equalities), the nonnegative orthant and second-order
// cones {(t, u) : ‖u‖ ≤ t}. P is positive semidefinite (setup checks it, docs/conic.md §Problem
// checks); only its upper triangle is read.
// The homogeneous embedding handles the quadratic objective natively (Clarabel's
// algorithm), so infeasibility and unboundedness end in a certificate, not a failure.
//
// Usage:
//   hoclbf::conic::Problem prob = ...;            // P (upper), q, A, b, cones
//   hoclbf::conic::Solver solver;
//   solver.setup(prob, settings);                 // allocates; throws InvalidProblem
//   const auto& r = solver.solve();               // allocation-free, noexcept
//   solver.update_q(new_q); solver.update_A(new_A_values); solver.solve();
//
// setup() fixes dimensions, sparsity patterns and cones and allocates everything.
// update_*() write new numbers with the same pattern; solve() allocates nothing and never
// throws. Bad numbers given to update_*() (NaN/Inf, wrong length) make the next solve()
// return Status::InvalidData instead of throwing.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hoclbf::conic {

enum class ConeType { Zero, Nonnegative, SecondOrder };

/// One block of K. Blocks are laid out in the order given, over consecutive rows of A.
struct Cone {
  ConeType type;
  int dim;
};

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// Problem data. P holds the upper triangle only (entries below the diagonal are an
/// error at setup); A is m×n; b has m entries; cone dimensions add up to m.
struct Problem {
  SparseMatrix P;
  Eigen::VectorXd q;
  SparseMatrix A;
  Eigen::VectorXd b;
  std::vector<Cone> cones;
};

enum class Backend {
  Automatic,  ///< dense for n + m ≤ Settings::dense_max_size, sparse otherwise
  Dense,      ///< reduced dense KKT factorisation, fastest at control-step sizes
  Sparse,     ///< sparse LDLᵀ of the quasi-definite KKT matrix, AMD ordering at setup
};

/// Plain values with documented defaults (see docs/conic.md).
struct Settings {
  int max_iter = 100;
  double time_limit_s = std::numeric_limits<double>::infinity();
  int verbose = 0;  ///< 0 silent; 1 prints an iteration table to stdout

  double tol_gap_abs = 1e-8;
  double tol_gap_rel = 1e-8;
  double tol_feas = 1e-8;
  double tol_infeas_abs = 1e-8;
  double tol_infeas_rel = 1e-8;
  double tol_ktratio = 1e-6;
  // Reduced-accuracy fallbacks: when progress stalls the solver accepts these and reports
  // Status::AlmostSolved / AlmostPrimalInfeasible / AlmostDualInfeasible.
  double reduced_tol_gap_abs = 5e-5;
  double reduced_tol_gap_rel = 5e-5;
  double reduced_tol_feas = 1e-4;
  double reduced_tol_infeas_abs = 5e-5;
  double reduced_tol_infeas_rel = 5e-5;
  double reduced_tol_ktratio = 1e-4;

  double max_step_fraction = 0.99;
  /// A combined step shorter than this ends the solve (insufficient progress): the
  /// reduced-accuracy tests then decide between Almost* and NumericalError.
  double min_terminate_step_length = 1e-4;

  bool equilibrate = true;
  int equilibrate_max_iter = 10;
  /// Ruiz stops before equilibrate_max_iter once a pass changes every row and column scale by
  /// a factor within [1 − this, 1 + this]; 0 always runs all passes. Negative: automatic, 0.1 on
  /// the dense backend and 0 on the sparse one (docs/conic.md §Equilibration).
  double equilibrate_tolerance = -1.0;
  double equilibrate_min_scaling = 1e-4;
  double equilibrate_max_scaling = 1e4;

  bool static_regularization = true;
  double static_regularization_constant = 1e-8;
  double static_regularization_proportional =
      std::numeric_limits<double>::epsilon() * std::numeric_limits<double>::epsilon();
  bool dynamic_regularization = true;
  double dynamic_regularization_eps = 1e-13;
  double dynamic_regularization_delta = 2e-7;

  bool iterative_refinement = true;
  double iterative_refinement_reltol = 1e-13;
  double iterative_refinement_abstol = 1e-12;
  int iterative_refinement_max_iter = 10;
  double iterative_refinement_stop_ratio = 5.0;
  /// Inexact Newton: the KKT solves of an iteration are refined only to
  /// max(abstol + reltol·‖rhs‖∞, this · μ), μ of the current (scaled) iterate; 0 always refines
  /// to abstol + reltol·‖rhs‖∞. Negative: automatic, 1e-2 on the dense backend and 0 on the
  /// sparse one (docs/conic.md §KKT backends).
  double iterative_refinement_mu_fraction = -1.0;

  Backend backend = Backend::Automatic;
  int dense_max_size = 200;  ///< n + m at or below which Automatic picks Dense
};

enum class Status {
  Unsolved,
  Solved,
  AlmostSolved,  ///< reduced accuracy
  PrimalInfeasible,
  AlmostPrimalInfeasible,
  DualInfeasible,
  AlmostDualInfeasible,
  MaxIterations,
  TimeLimit,
  NumericalError,
  InvalidData,
};

/// "solved", "primal_infeasible", … — the spelling used in JSON and logs.
std::string_view to_string(Status status);
bool is_solved(Status status);      ///< Solved or AlmostSolved
bool is_infeasible(Status status);  ///< (Almost)PrimalInfeasible

struct Result {
  Status status = Status::Unsolved;
  // On Solved: the optimal point. On PrimalInfeasible: z is the certificate
  // (Aᵀz ≈ 0, bᵀz < 0, z ∈ K*), normalised so bᵀz = −1. On DualInfeasible: x is the
  // certificate (Px ≈ 0, Ax ∈ −K, qᵀx < 0), normalised so qᵀx = −1. A problem that is both
  // is reported PrimalInfeasible when a feasibility solve certifies it; message says which
  // (docs/conic.md §Certificates).
  Eigen::VectorXd x, s, z;
  double objective = std::numeric_limits<double>::quiet_NaN();
  double dual_objective = std::numeric_limits<double>::quiet_NaN();
  int iterations = 0;
  double primal_residual = std::numeric_limits<double>::quiet_NaN();
  double dual_residual = std::numeric_limits<double>::quiet_NaN();
  double gap = std::numeric_limits<double>::quiet_NaN();
  double solve_time_s = 0.0;
  Backend backend_used = Backend::Automatic;
  std::string_view message;  ///< static text, e.g. which data entry was invalid
  double kappa_tau_ratio = std::numeric_limits<double>::quiet_NaN();  ///< κ/τ at exit
};

/// Thrown by setup() (never by update/solve). what() names the field and index; also thrown
/// for a P that is not positive semidefinite within 1e-9·‖P‖∞.
class InvalidProblem : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Solver {
 public:
  Solver();
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// Validates and copies the problem, fixes patterns, allocates the workspace.
  void setup(const Problem& problem, const Settings& settings = {});

  /// New numbers with the pattern given at setup: values in the order of the CSC
  /// valuePtr() of P (upper triangle) and A. Return false (and mark the data invalid
  /// for the next solve) when a length is wrong, a value is not finite, or (update_P) a
  /// diagonal entry is negative — update_P checks only that necessary condition of P ⪰ 0.
  /// Never allocate, never throw.
  bool update_P(std::span<const double> P_values) noexcept;
  bool update_q(std::span<const double> q) noexcept;
  bool update_A(std::span<const double> A_values) noexcept;
  bool update_b(std::span<const double> b) noexcept;

  const Result& solve() noexcept;
  const Result& result() const noexcept;

  /// The current unscaled data, as last given (for dumps and re-solves).
  const Problem& problem() const noexcept;
  const Settings& settings() const noexcept;
  bool is_setup() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoclbf::conic
