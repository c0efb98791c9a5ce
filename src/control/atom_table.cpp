// The atom table (docs/control.md §Atoms): value, convexity and cone rows of every atom kind.
#include "atom_table.hpp"

#include <cmath>

namespace hoclbf::control::detail {

namespace {

// ‖u_S‖₂ — convex; epigraph (t, u_S) ∈ SOC.
double norm_value(const Atom& a, const Eigen::VectorXd& u) {
  double value = 0.0;
  for (int i : a.inputs) value += u(i) * u(i);
  return std::sqrt(value);
}
void norm_cone(const Atom& a, int t, RowSink& sink) {
  int r = sink.row(a.name + " epigraph", 0.0);
  sink.entry(r, t, -1.0);
  for (int i : a.inputs) {
    r = sink.row(a.name + " epigraph", 0.0);
    sink.entry(r, i, -1.0);
  }
  sink.cone(1 + static_cast<int>(a.inputs.size()));
}

// √u_i — concave; hypograph t ≤ √u_i as t ≥ 0 (orthant; exact: the best t = √u_i ≥ 0,
// docs/control.md) and t² ≤ u_i ⇔ (u_i + 1, 2t, u_i − 1) ∈ SOC, which implies u_i ≥ 0.
double sqrt_value(const Atom& a, const Eigen::VectorXd& u) {
  return std::sqrt(u(a.inputs[0]));
}
void sqrt_orthant(const Atom& a, int t, RowSink& sink) {
  const int r = sink.row(a.name + " hypograph", 0.0);
  sink.entry(r, t, -1.0);
}
void sqrt_cone(const Atom& a, int t, RowSink& sink) {
  const int i = a.inputs[0];
  int r = sink.row(a.name + " hypograph", 1.0);
  sink.entry(r, i, -1.0);
  r = sink.row(a.name + " hypograph", 0.0);
  sink.entry(r, t, -2.0);
  r = sink.row(a.name + " hypograph", -1.0);
  sink.entry(r, i, -1.0);
  sink.cone(3);
}

// u_i² — convex; epigraph t ≥ u_i² ⇔ (t + 1, 2u_i, t − 1) ∈ SOC.
double square_value(const Atom& a, const Eigen::VectorXd& u) {
  return u(a.inputs[0]) * u(a.inputs[0]);
}
void square_cone(const Atom& a, int t, RowSink& sink) {
  const int i = a.inputs[0];
  int r = sink.row(a.name + " epigraph", 1.0);
  sink.entry(r, t, -1.0);
  r = sink.row(a.name + " epigraph", 0.0);
  sink.entry(r, i, -2.0);
  r = sink.row(a.name + " epigraph", -1.0);
  sink.entry(r, t, -1.0);
  sink.cone(3);
}

constexpr AtomRule kNorm{"norm", true, false, norm_value, nullptr, norm_cone};
constexpr AtomRule kSqrt{"sqrt", false, true, sqrt_value, sqrt_orthant, sqrt_cone};
constexpr AtomRule kSquare{"square", true, true, square_value, nullptr, square_cone};

}  // namespace

const AtomRule& atom_rule(AtomKind kind) {
  switch (kind) {
    case AtomKind::Norm:
      return kNorm;
    case AtomKind::Sqrt:
      return kSqrt;
    case AtomKind::Square:
      return kSquare;
  }
  throw SetupError("atom kind " + std::to_string(static_cast<int>(kind)) +
                   " has no entry in the atom table (src/control/atom_table.cpp)");
}

}  // namespace hoclbf::control::detail
