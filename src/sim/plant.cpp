// Plants of the closed loop (docs/simulation.md §Plant).
#include "hoclbf/sim/plant.hpp"

#include <stdexcept>
#include <string>

namespace hoclbf::sim {

void validate(PlantLayout& L, int n, int m) {
  if (static_cast<int>(L.state.size()) != n)
    throw std::invalid_argument("plant: " + std::to_string(L.state.size()) +
                                " state names for a state of dimension " + std::to_string(n));
  if (static_cast<int>(L.input.size()) != m)
    throw std::invalid_argument("plant: " + std::to_string(L.input.size()) +
                                " input names for an input of dimension " + std::to_string(m));
  if (L.state_groups.empty())
    for (int i = 0; i < n; ++i)
      L.state_groups.push_back({L.state[static_cast<std::size_t>(i)], i, 1});
  int next = 0;
  for (const auto& g : L.state_groups) {
    if (g.offset != next || g.size < 1)
      throw std::invalid_argument("plant: state group \"" + g.name + "\" must start at " +
                                  std::to_string(next) +
                                  " with size >= 1 (groups cover the state in order)");
    next += g.size;
  }
  if (next != n)
    throw std::invalid_argument("plant: state groups cover " + std::to_string(next) + " of " +
                                std::to_string(n) + " state entries");
}

SystemPlant::SystemPlant(control::System system, PlantLayout layout, DisturbanceMatrix E)
    : system_(std::move(system)), layout_(std::move(layout)), E_(std::move(E)) {
  const int n = system_.state_dim();
  validate(layout_, n, system_.input_dim());
  if (!layout_.disturbance.empty() && !E_)
    throw std::invalid_argument(
        "SystemPlant: disturbance channels named but no disturbance matrix E(x)");
  f_ = Eigen::VectorXd::Zero(n);
  w_ = Eigen::VectorXd::Zero(system_.augmented_input_dim());
  B_ = Eigen::MatrixXd::Zero(n, system_.augmented_input_dim());
  E_buf_ = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(layout_.disturbance.size()));
}

void SystemPlant::dynamics(double, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                           const Eigen::VectorXd& d, Eigen::VectorXd& xdot) noexcept {
  // ẋ = f(x) + B(x) w(u) (docs/method.md §1) + E(x) d, with preallocated f, B, w, E.
  system_.drift<double>(x, f_);
  system_.input_matrix(x, B_);
  system_.augmented_input(u, w_);
  xdot = f_;
  xdot.noalias() += B_ * w_;
  if (d.size() != 0 && E_buf_.cols() == d.size()) {
    E_(x, E_buf_);
    xdot.noalias() += E_buf_ * d;
  }
}

}  // namespace hoclbf::sim
