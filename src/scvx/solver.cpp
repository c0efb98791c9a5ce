// The public scvx::Solver: setup (validation, the SOCP pattern, the conic solver's setup),
// the solve entry points and the straight-line initial guess (docs/scvx.md §3).
#include <algorithm>
#include <cmath>
#include <memory>

#include "solver_impl.hpp"

namespace hoclbf::scvx {

using detail::Clock;
using detail::fail;
using detail::seconds_since;

Solver::Solver() : impl_(std::make_unique<Impl>()) {}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

void Solver::setup(const LandingProblem& problem, const Settings& settings) {
  validate(problem);
  validate(settings);
  if (settings.velocity_frame == VelocityFrame::Inertial) {
    bool v_fixed = false, q_fixed = true;
    for (int i = 0; i < 3; ++i) v_fixed |= problem.final_fixed[static_cast<std::size_t>(4 + i)];
    for (int i = 0; i < 4; ++i) q_fixed &= problem.final_fixed[static_cast<std::size_t>(7 + i)];
    if (v_fixed && !q_fixed)
      fail("LandingProblem.final_fixed (attitude)", "free",
           "an imposed final velocity needs the final attitude imposed with "
           "Settings.velocity_frame = inertial (v_I = C_IB(q_f) v_B)");
  }
  const auto t0 = Clock::now();
  auto impl = std::make_unique<Impl>();
  Impl& d = *impl;
  d.problem = problem;
  d.settings = settings;
  d.model = models::Rocket6DoF(problem.vehicle);
  d.disc = std::make_unique<Discretization>(d.model, settings.K, settings.rk4_substeps,
                                            settings.velocity_frame);
  d.build();
  d.checker =
      std::make_unique<detail::PathChecker>(problem, settings.K, settings.path_check_samples);
  d.flow_ode.set_settings(detail::reintegration_settings(settings.K));
  // Numbers of the straight-line guess, so the data handed to setup are representative.
  Eigen::MatrixXd X0, U0;
  double sigma0 = 0.0;
  d.callback = impl_ ? std::move(impl_->callback) : nullptr;
  impl_ = std::move(impl);
  initial_guess(X0, U0, sigma0);
  d.X_ref = X0;
  d.U_ref = U0;
  d.sigma_ref = sigma0;
  if (std::isfinite(d.disc->compute(X0, U0, sigma0))) d.write_iteration_data();
  d.write_trust_region();
  d.socp.A =
      Eigen::Map<const conic::SparseMatrix>(d.m, d.n, d.socp.A.nonZeros(), d.socp.A.outerIndexPtr(),
                                            d.socp.A.innerIndexPtr(), d.A_values.data());
  d.socp.b = Eigen::Map<const Eigen::VectorXd>(d.b_values.data(), d.m);
  d.socp.q = Eigen::Map<const Eigen::VectorXd>(d.q_values.data(), d.n);
  d.socp.P =
      Eigen::Map<const conic::SparseMatrix>(d.n, d.n, d.socp.P.nonZeros(), d.socp.P.outerIndexPtr(),
                                            d.socp.P.innerIndexPtr(), d.P_values.data());
  d.socp_solver.setup(d.socp, settings.socp);
  d.result = Result{};
  d.result.history.reserve(
      static_cast<std::size_t>(settings.max_iterations + settings.max_polish_iterations));
  d.result.X = Eigen::MatrixXd::Zero(kNx, settings.K);
  d.result.U = Eigen::MatrixXd::Zero(kNu, settings.K);
  d.result.nu = Eigen::MatrixXd::Zero(kNx, settings.K - 1);
  d.result.setup_time_s = seconds_since(t0);
}

void Solver::set_progress_callback(std::function<void(const IterationInfo&)> callback) {
  impl_->callback = std::move(callback);
}

const Result& Solver::solve() noexcept {
  Impl& d = *impl_;
  if (d.K == 0) {
    d.result.status = Status::Unsolved;
    return d.result;
  }
  // The guess is written straight into the reference buffers: no allocation here.
  double sigma0 = 0.0;
  initial_guess(d.X_ref, d.U_ref, sigma0);
  return d.run(d.X_ref, d.U_ref, sigma0);
}

const Result& Solver::solve(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0,
                            double sigma0) noexcept {
  Impl& d = *impl_;
  if (d.K == 0) return d.result;
  if (X0.rows() != kNx || X0.cols() != d.K || U0.rows() != kNu || U0.cols() != d.K)
    return d.run(X0, U0, sigma0);  // reports the size mismatch
  // The guess comes in the model's coordinates (body-frame velocity).
  for (int k = 0; k < d.K; ++k) d.X_ref.col(k) = to_frame(d.settings.velocity_frame, X0.col(k));
  d.U_ref = U0;
  return d.run(d.X_ref, d.U_ref, sigma0);
}

const Result& Solver::result() const noexcept {
  return impl_->result;
}
const LandingProblem& Solver::problem() const noexcept {
  return impl_->problem;
}
const Settings& Solver::settings() const noexcept {
  return impl_->settings;
}
const conic::Problem& Solver::socp() const noexcept {
  return impl_->socp_solver.problem();
}

void Solver::initial_guess(Eigen::MatrixXd& X, Eigen::MatrixXd& U, double& sigma) const {
  const Impl& d = *impl_;
  const int K = d.settings.K;
  const LandingProblem& p = d.problem;
  X.resize(kNx, K);
  U.resize(kNu, K);
  const VelocityFrame frame = d.settings.velocity_frame;
  const StateVector x_start = to_frame(frame, p.x_initial);
  const StateVector x_target = to_frame(frame, p.x_final);
  StateVector x_end = x_start;  // free final entries: stay at the initial value …
  for (int i = 0; i < kNx; ++i)
    if (p.final_fixed[static_cast<std::size_t>(i)]) x_end(i) = x_target(i);
  // Mass: the hover burn over the guessed time, ṁ = −α m₀‖g‖ (a guess that ends at m_dry,
  // as in the published straight-line guess, is far from any flyable mass profile when
  // α t_f ‖T‖ ≪ m₀ − m_dry and costs the first iterations large mass virtual controls).
  const double m0 = p.x_initial(models::Rocket6DoF::kMass);
  x_end(models::Rocket6DoF::kMass) =
      std::max(p.vehicle.m_dry, m0 - p.vehicle.alpha * m0 * p.vehicle.g_I.norm() * p.t_f_guess);
  for (int k = 0; k < K; ++k) {
    const double a2 = static_cast<double>(k) / static_cast<double>(K - 1);
    const double a1 = 1.0 - a2;
    StateVector x = a1 * x_start + a2 * x_end;
    auto q = x.segment<4>(models::Rocket6DoF::kAttitude);
    q.normalize();
    X.col(k) = x;
    U.col(k) = d.model.hover_input(x);  // depends on mass and attitude only; no roll torque
  }
  sigma = p.t_f_guess;
}

}  // namespace hoclbf::scvx
