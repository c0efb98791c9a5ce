// A control::Controller as the closed loop's control law (docs/simulation.md §Control law).
#include "hoclbf/sim/controller_law.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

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

// The largest relaxation σ of a solved step's soft CBF rows (0: none).
double largest_slack(const control::StepResult& r) noexcept {
  double slack = 0.0;
  for (Eigen::Index k = 0; k < r.cbf_slack.size(); ++k)
    if (std::isfinite(r.cbf_slack(k))) slack = std::max(slack, r.cbf_slack(k));
  return slack;
}

}  // namespace

ControllerLaw::ControllerLaw(control::Controller controller)
    : controller_(std::make_unique<control::Controller>(std::move(controller))) {
  for (const auto& c : controller_->clfs()) layout_.clf.push_back(c.name);
  for (const auto& c : controller_->cbfs()) {
    layout_.cbf.push_back(c.name);
    // p̃ has one coefficient per order (method.md §3): name them <cbf>_1 … <cbf>_m.
    // With a nonlinear first class-K function (alpha1) there is one: <cbf>.
    const int count = control::class_k_count(c);
    if (count == 1) {
      layout_.class_k.push_back(c.name);
    } else {
      for (int k = 1; k <= count; ++k) layout_.class_k.push_back(c.name + "_" + std::to_string(k));
    }
  }
}

ControllerLaw::ControllerLaw(control::Controller controller,
                             std::vector<control::Controller> fallbacks)
    : ControllerLaw(std::move(controller)) {
  fallbacks_ = std::move(fallbacks);
  const auto& cbfs = controller_->cbfs();
  for (std::size_t i = 0; i < fallbacks_.size(); ++i) {
    const control::Controller& f = fallbacks_[i];
    if (f.system().state_dim() != controller_->system().state_dim() ||
        f.system().input_dim() != controller_->system().input_dim())
      throw std::invalid_argument("controller law: fallback level " + std::to_string(i + 1) +
                                  " has other state/input dimensions than the primary");
    std::vector<int> map;
    for (const auto& c : cbfs) map.push_back(f.cbf_index(c.name));
    shared_cbf_.push_back(std::move(map));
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
  report.fallback_level = 0;
  report.slack = control::is_solved(r.status) ? largest_slack(r) : 0.0;
  // InvalidState is a bad estimate, not a hard program: no fallback can do better.
  if (control::is_solved(r.status) || r.status == control::StepStatus::InvalidState) return;
  for (std::size_t i = 0; i < fallbacks_.size(); ++i) {
    control::Controller& f = fallbacks_[i];
    for (std::size_t k = 0; k < shared_cbf_[i].size(); ++k)
      if (shared_cbf_[i][k] >= 0)
        f.set_cbf_active(shared_cbf_[i][k], controller_->cbf_active(static_cast<int>(k)));
    const control::StepResult& fr = f.step(t, x);
    report.solver_iterations += fr.iterations;
    if (!control::is_solved(fr.status) || !fr.u.allFinite()) continue;
    u = fr.u;
    report.fallback_level = static_cast<int>(i) + 1;
    report.slack = largest_slack(fr);
    // A fallback with the primary's rows reports its own δ, c and p̃ (same columns).
    if (fr.delta.size() == report.delta.size() && fr.p.size() == report.class_k.size()) {
      report.delta = fr.delta;
      report.rate = fr.c;
      report.class_k = fr.p;
    }
    return;
  }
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
  for (control::Controller& f : fallbacks_) f.reset(x0);
}

void ControllerLaw::prepare(double t, const Eigen::VectorXd& x) noexcept {
  if (control::ReferenceSource* s = controller_->reference_source()) s->prepare(t, x);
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
