// The atom table (docs/control.md §Atoms, docs/method.md §1): every input atom kind in ONE
// entry — its name, convexity, input count, value φ(u) and second-order-cone rows. A new
// AtomKind is one case in atom_rule(); the switch has no default, so a kind without an entry
// is a -Wswitch warning (an error under -Werror) and, should one slip through, a SetupError
// at setup — never a silent fallback to another atom's cone.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "hoclbf/control/system.hpp"

namespace hoclbf::control::detail {

/// Where an atom's rows go while the program is built (controller program builder).
class RowSink {
 public:
  virtual ~RowSink() = default;
  /// A new row named `name` with right-hand side b; returns its index.
  virtual int row(const std::string& name, double b) = 0;
  /// A value of A at (row, col); A x + s = b with s in the row's cone.
  virtual void entry(int row, int col, double value) = 0;
  /// The rows added since the last cone() form one second-order cone of this dimension.
  virtual void cone(int dim) = 0;
};

struct AtomRule {
  std::string_view name;  ///< "norm", "sqrt", "square"
  bool convex;            ///< epigraph t ≥ φ(u) (true) or hypograph t ≤ φ(u) (false)
  bool single_input;      ///< takes exactly one input index
  /// φ(u) (for simulation: w = (u, φ(u))).
  double (*value)(const Atom& atom, const Eigen::VectorXd& u);
  /// Orthant (nonnegative) rows of the atom's representation, or nullptr.
  void (*orthant_rows)(const Atom& atom, int t_col, RowSink& sink);
  /// The atom's second-order-cone rows (each group closed by sink.cone()).
  void (*cone_rows)(const Atom& atom, int t_col, RowSink& sink);
};

/// The entry of `kind`; throws SetupError for a value with no entry.
const AtomRule& atom_rule(AtomKind kind);

}  // namespace hoclbf::control::detail
