// The system description and its atoms (docs/method.md §1).
#include "hoclbf/control/system.hpp"

#include <cmath>
#include <string>

#include "atom_table.hpp"

namespace hoclbf::control {

std::string_view to_string(AtomKind k) {
  return detail::atom_rule(k).name;
}

bool is_convex(AtomKind k) {
  return detail::atom_rule(k).convex;
}

void System::validate() const {
  if (n_ < 1) throw SetupError("system: state_dim must be ≥ 1, got " + std::to_string(n_));
  if (m_u_ < 1) throw SetupError("system: input_dim must be ≥ 1, got " + std::to_string(m_u_));
  if (!drift_) throw SetupError("system: drift function is empty");
  if (!input_matrix_) throw SetupError("system: input_matrix function is empty");
  for (std::size_t j = 0; j < atoms_.size(); ++j) {
    const Atom& a = atoms_[j];
    const std::string where = "system: atoms[" + std::to_string(j) + "] '" + a.name + "'";
    if (a.name.empty()) throw SetupError(where + ": name is empty");
    if (a.inputs.empty()) throw SetupError(where + ": inputs is empty");
    if (detail::atom_rule(a.kind).single_input && a.inputs.size() != 1)
      throw SetupError(where + ": a " + std::string(to_string(a.kind)) +
                       " atom takes exactly one input index, got " +
                       std::to_string(a.inputs.size()));
    for (std::size_t i = 0; i < a.inputs.size(); ++i)
      if (a.inputs[i] < 0 || a.inputs[i] >= m_u_)
        throw SetupError(where + ": inputs[" + std::to_string(i) +
                         "] = " + std::to_string(a.inputs[i]) + " is outside [0, " +
                         std::to_string(m_u_) + ")");
  }
}

void System::augmented_input(const Eigen::VectorXd& u, Eigen::VectorXd& w) const {
  w.resize(augmented_input_dim());
  w.head(m_u_) = u;
  for (int j = 0; j < atom_count(); ++j) {
    const Atom& a = atoms_[static_cast<std::size_t>(j)];
    const double value = detail::atom_rule(a.kind).value(a, u);
    w(m_u_ + j) = value;
  }
}

Eigen::VectorXd System::dynamics(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const {
  Eigen::VectorXd f(n_);
  drift(x, f);
  Eigen::MatrixXd B(n_, augmented_input_dim());
  B.setZero();
  input_matrix(x, B);
  Eigen::VectorXd w;
  augmented_input(u, w);
  return f + B * w;
}

}  // namespace hoclbf::control
