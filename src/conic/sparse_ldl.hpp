// Sparse LDLᵀ factorisation of a symmetric quasi-definite matrix (internal to hoclbf::conic).
//
// The interior-point KKT matrix [P+εI, Aᵀ; A, −(H+δI)] is quasi-definite: every symmetric
// permutation of it has an LDLᵀ factorisation with D of known signs (Vanderbei 1995), so no
// pivoting is needed and the pattern of L is fixed once. This is the up-looking algorithm of
// Davis' LDL / Goulart–Stellato's QDLDL: fill-reducing ordering (AMD), elimination tree,
// column counts and the row patterns of L at setup, then a numeric phase (no tree walk, no
// allocation) and solves that allocate nothing.
//
//   SparseLdl ldl;
//   ldl.analyze(K_upper, signs);          // allocates: ordering, etree, pattern of L
//   ldl.set_values(K_values);             // O(nnz) scatter through the precomputed map
//   ldl.factor({.enabled = true, .eps = 1e-13, .delta = 2e-7});   // no allocation
//   ldl.solve(rhs);                       // in place, permutation included, no allocation
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <span>
#include <vector>

namespace hoclbf::conic::detail {

/// How pivots of the wrong sign or too small a magnitude are treated during factor().
/// With `enabled`, a pivot d whose expected sign is σ ∈ {+1, −1} and σ·d ≤ eps is replaced
/// by σ·max(delta, relative_delta·scale) (Clarabel's dynamic regularisation, made relative);
/// the replacements are counted. `scale` = |C_kk| + Σᵢ |L_ki·D_i·L_ki| is the size of the terms
/// whose difference is the pivot. Why relative: a wrong-sign pivot of a badly scaled matrix
/// (interior-point KKT near the optimum: H spans 1e−12 … 1e12) is the rounding error of that
/// difference; replacing it by a fixed 2e−7 when the terms are 1e12 makes L(:,k) ~ 1e19 and the
/// rest of the factor overflows (CVXOPT suite LPs p0178, p0372). relative_delta sits a few
/// orders above the rounding level (≈ 1e−14·scale): the pivot stays well below the terms it
/// replaces (refinement against K₀ corrects the perturbation), and L stays bounded. The window
/// is narrow — smaller values bring the replacements of badly scaled SOCPs back towards the
/// rounding level, larger ones perturb some staircase SOCPs more than refinement recovers — so
/// change it only against both the CVXOPT suite and tests/conic_sparse.
struct DynamicRegularization {
  bool enabled = true;
  double eps = 1e-13;
  double delta = 2e-7;
  double relative_delta = 1e-11;
};

enum class LdlOrdering {
  Amd,      ///< approximate minimum degree on the pattern of the matrix (Eigen's AMD)
  Natural,  ///< identity: pivots in the given order (tests, already-ordered matrices)
};

class SparseLdl {
 public:
  using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

  /// Symbolic phase. `upper` is the upper triangle (diagonal included, nothing below it) of a
  /// square symmetric matrix, compressed CSC; only its pattern is read. `signs[i]` (+1 or −1)
  /// is the expected sign of pivot i in the ORIGINAL numbering. Throws std::invalid_argument
  /// naming the offending entry for a non-square matrix, an entry below the diagonal, or a
  /// sign that is not ±1. Allocates everything factor() and solve() use.
  void analyze(const SparseMatrix& upper, std::span<const int> signs,
               LdlOrdering ordering = LdlOrdering::Amd);
  /// Symbolic phase with a caller-chosen elimination order: `order[k]` is the original index
  /// pivoted k-th (a permutation of 0 … n−1). Same checks as above, plus std::invalid_argument
  /// naming the entry when `order` is not a permutation.
  void analyze(const SparseMatrix& upper, std::span<const int> signs, std::span<const int> order);

  int size() const noexcept { return n_; }
  /// Number of stored entries of the analysed upper triangle (= length of set_values input).
  int input_nonzeros() const noexcept { return static_cast<int>(slot_map_.size()); }
  /// Number of strictly-lower entries of L (the fill is nonzeros_L − off-diagonal input).
  int nonzeros_L() const noexcept { return static_cast<int>(Li_.size()); }

  /// perm()[k] = original index of the k-th pivot.
  std::span<const int> perm() const noexcept { return perm_; }

  /// slot_map()[p] = position in permuted_values() of value slot p of the analysed matrix
  /// (the order of its valuePtr()). Callers updating a few entries write through it.
  std::span<const int> slot_map() const noexcept { return slot_map_; }
  /// Values of the permuted upper triangle PKPᵀ that factor() reads.
  std::span<double> permuted_values() noexcept { return Cx_; }

  /// Scatter all values, in the valuePtr() order of the analysed matrix. O(nnz), no allocation.
  /// Returns false (and changes nothing) when the length differs from input_nonzeros().
  bool set_values(std::span<const double> values) noexcept;
  /// Write value slot p (valuePtr() order of the analysed matrix).
  void set_value(int p, double value) noexcept { Cx_[slot_map_[p]] = value; }

  /// Numeric factorisation of the current values. No allocation, never throws. Returns false
  /// when a pivot is zero or not finite after (optional) dynamic regularisation; the factor
  /// is then unusable until the next successful factor().
  bool factor(const DynamicRegularization& reg) noexcept;
  /// Pivots replaced by ±delta in the last factor().
  int regularized_pivots() const noexcept { return regularized_pivots_; }
  bool is_factored() const noexcept { return factored_; }
  /// D in pivot order: pivots()[k] belongs to original index perm()[k] (diagnostics, tests).
  std::span<const double> pivots() const noexcept { return D_; }

  /// x ← (PᵀLDLᵀP)⁻¹ x in place (x in the original numbering). No allocation, never throws;
  /// does nothing useful unless is_factored().
  void solve(Eigen::Ref<Eigen::VectorXd> x) noexcept;

 private:
  // Checks shared by both analyze() overloads (throws naming the offending entry).
  static void check_input(const SparseMatrix& upper, std::span<const int> signs);
  // Everything after the ordering: perm_ must hold the elimination order.
  void analyze_ordered(const SparseMatrix& upper, std::span<const int> signs);

  int n_ = 0;
  std::vector<int> perm_;      // perm_[k] = original index at position k
  std::vector<int> iperm_;     // iperm_[i] = position of original index i
  std::vector<int> slot_map_;  // input value slot → slot in Cx_
  std::vector<int8_t> signs_;  // expected pivot signs, permuted numbering

  // Permuted upper triangle C = PKPᵀ, CSC.
  std::vector<int> Cp_, Ci_;
  std::vector<double> Cx_;

  // Strictly lower L, CSC with rows ascending in each column; pattern fixed at analyze().
  std::vector<int> Lp_, Li_;
  std::vector<double> Lx_;
  std::vector<double> D_, Dinv_;

  // Row patterns of L, precomputed so factor() needs no elimination-tree walk: row k of L
  // has entries row_[Rp_[k]..Rp_[k+1]), columns ascending (hence a valid elimination order).
  // Each carries what the inner loop needs, side by side: the column i, the first L slot of
  // column i, and the slot of L(k, i) — the entries of column i above row k lie in between.
  struct RowEntry {
    int col, begin, slot;
  };
  std::vector<int> Rp_;
  std::vector<RowEntry> row_;

  std::vector<double> y_;     // dense accumulator of the current row
  std::vector<double> work_;  // permuted right-hand side in solve()

  int regularized_pivots_ = 0;
  bool factored_ = false;
};

}  // namespace hoclbf::conic::detail
