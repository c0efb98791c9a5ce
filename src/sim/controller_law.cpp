// A control::Controller as the closed loop's control law (docs/simulation.md §Control law).
#include "hoclbf/sim/controller_law.hpp"

#include <limits>

#include "hoclbf/control/controller.hpp"

namespace hoclbf::sim {

namespace {

StepStatus from_control(control::StepStatus s) noexcept {
  switch (s) {
    case control::StepStatus::Solved:
      return StepStatus::Ok;
    case control::StepStatus::ReducedAccuracy:
      return StepStatus::ReducedAccuracy;
    case control::StepStatus::Infeasible:
      return StepStatus::Infeasible;
    case control::StepStatus::Nonconvex:
      return StepStatus::Nonconvex;
    case control::StepStatus::SolverFailed:
      return StepStatus::SolverFailed;
    case control::StepStatus::InvalidState:
      return StepStatus::InvalidState;
  }
  return StepStatus::SolverFailed;
}

}  // namespace

ControllerLaw::ControllerLaw(control::Controller controller)
    : controller_(std::make_unique<control::Controller>(std::move(controller))) {
  for (const auto& c : controller_->clfs()) layout_.clf.push_back(c.name);
  for (const auto& c : controller_->cbfs()) {
    layout_.cbf.push_back(c.name);
    // p̃ has one coefficient per order (method.md §3): name them <cbf>_1 … <cbf>_m.
    if (c.relative_degree == 1) {
      layout_.class_k.push_back(c.name);
    } else {
      for (int k = 1; k <= c.relative_degree; ++k)
        layout_.class_k.push_back(c.name + "_" + std::to_string(k));
    }
  }
}

ControllerLaw::~ControllerLaw() = default;
ControllerLaw::ControllerLaw(ControllerLaw&&) noexcept = default;
ControllerLaw& ControllerLaw::operator=(ControllerLaw&&) noexcept = default;

void ControllerLaw::control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                            StepReport& report) noexcept {
  const control::StepResult& r = controller_->step(t, x);
  report.status = from_control(r.status);
  report.message = r.message;
  report.solver_iterations = r.iterations;
  u = r.u;
  report.clf = r.clf_value;
  report.delta = r.delta;
  report.rate = r.c;
  report.class_k = r.p;
}

void ControllerLaw::safety(double, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept {
  const auto& cbfs = controller_->cbfs();
  for (std::size_t k = 0; k < cbfs.size(); ++k) {
    const double value = cbfs[k].h(x);
    const bool counts = controller_->cbf_active(static_cast<int>(k)) || value >= 0.0;
    h(static_cast<Eigen::Index>(k)) = counts ? value : std::numeric_limits<double>::infinity();
  }
}

void ControllerLaw::reset(const Eigen::VectorXd& x0) {
  controller_->reset(x0);
}

int ControllerLaw::state_dim() const noexcept {
  return controller_->system().state_dim();
}
int ControllerLaw::input_dim() const noexcept {
  return controller_->system().input_dim();
}

std::string_view ControllerLaw::latest_message() const noexcept {
  return controller_->result().message;
}

const conic::Problem& ControllerLaw::latest_program() const noexcept {
  return controller_->problem();
}

const conic::Settings& ControllerLaw::latest_program_settings() const noexcept {
  return controller_->settings().solver;
}

}  // namespace hoclbf::sim
