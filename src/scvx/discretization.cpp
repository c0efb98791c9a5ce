// Exact FOH discretisation of the rocket about a reference (docs/method.md §10,
// docs/scvx.md §2): the reference state and its flow-map sensitivities are integrated
// together with RK4 over each interval.
#include "hoclbf/scvx/discretization.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hoclbf/math/autodiff.hpp"

namespace hoclbf::scvx {

namespace {

using R = models::Rocket6DoF;

// The model's right-hand side in coordinates (m, r, v_I, q, ω) (docs/scvx.md §2).
template <class S>
void inertial_dynamics(const R& model, const Eigen::Matrix<S, kNx, 1>& xt,
                       const Eigen::Matrix<S, kNu, 1>& u, Eigen::Matrix<S, kNx, 1>& dxt) {
  using SI = math::Dual<S>;
  const Eigen::Matrix<S, 4, 1> q = xt.template segment<4>(R::kAttitude);
  const S qn2 = q.squaredNorm();
  Eigen::Matrix<S, kNx, 1> xb = xt;
  // dcm(q) = ‖q‖² C for the homogeneous form, so dcm(q)ᵀ v_I / ‖q‖⁴ inverts v_I = dcm(q) v_B.
  xb.template segment<3>(R::kVelocity) =
      (math::dcm(q).transpose() * xt.template segment<3>(R::kVelocity)) / (qn2 * qn2);
  model.dynamics(xb, u, dxt);  // ṁ, ṙ (= v_I), v̇_B, q̇, ω̇
  // v̇_I = d/dt [dcm(q) v_B]: the tangent of dcm(q + ε q̇)(v_B + ε v̇_B).
  Eigen::Matrix<SI, 4, 1> qe;
  Eigen::Matrix<SI, 3, 1> ve;
  for (int i = 0; i < 4; ++i) qe(i) = SI(q(i), dxt(R::kAttitude + i));
  for (int i = 0; i < 3; ++i) ve(i) = SI(xb(R::kVelocity + i), dxt(R::kVelocity + i));
  const Eigen::Matrix<SI, 3, 1> w = math::dcm(qe) * ve;
  for (int i = 0; i < 3; ++i) dxt(R::kVelocity + i) = w(i).d;
}

template <class S>
void dynamics_in(const R& model, VelocityFrame frame, const Eigen::Matrix<S, kNx, 1>& x,
                 const Eigen::Matrix<S, kNu, 1>& u, Eigen::Matrix<S, kNx, 1>& dx) {
  if (frame == VelocityFrame::Inertial)
    inertial_dynamics(model, x, u, dx);
  else
    model.dynamics(x, u, dx);
}

}  // namespace

StateVector to_frame(VelocityFrame frame, const StateVector& x_body) {
  StateVector x = x_body;
  if (frame == VelocityFrame::Inertial)
    x.segment<3>(R::kVelocity) = math::dcm(Eigen::Vector4d(x_body.segment<4>(R::kAttitude))) *
                                 x_body.segment<3>(R::kVelocity);
  return x;
}

StateVector from_frame(VelocityFrame frame, const StateVector& x_frame) {
  StateVector x = x_frame;
  if (frame == VelocityFrame::Inertial) {
    const Eigen::Vector4d q = x_frame.segment<4>(R::kAttitude);
    const double qn2 = q.squaredNorm();
    x.segment<3>(R::kVelocity) =
        (math::dcm(q).transpose() * x_frame.segment<3>(R::kVelocity)) / (qn2 * qn2);
  }
  return x;
}

StateVector frame_dynamics(const models::Rocket6DoF& model, VelocityFrame frame,
                           const StateVector& x, const InputVector& u) noexcept {
  StateVector dx;
  dynamics_in(model, frame, x, u, dx);
  return dx;
}

void rocket_jacobians(const models::Rocket6DoF& model, VelocityFrame frame, const StateVector& x,
                      const InputVector& u, StateVector& f, StateMatrix& f_x,
                      InputMatrix& f_u) noexcept {
  using D = math::Dual<double>;
  Eigen::Matrix<D, kNx, 1> xd;
  Eigen::Matrix<D, kNu, 1> ud;
  Eigen::Matrix<D, kNx, 1> fd;
  for (int i = 0; i < kNx; ++i) xd(i) = D(x(i), 0.0);
  for (int i = 0; i < kNu; ++i) ud(i) = D(u(i), 0.0);
  // One forward pass per direction e_j of (x, u): the tangent of f is column j of [f_x f_u].
  for (int j = 0; j < kNx + kNu; ++j) {
    if (j < kNx)
      xd(j).d = 1.0;
    else
      ud(j - kNx).d = 1.0;
    dynamics_in(model, frame, xd, ud, fd);
    for (int i = 0; i < kNx; ++i) {
      if (j < kNx)
        f_x(i, j) = fd(i).d;
      else
        f_u(i, j - kNx) = fd(i).d;
    }
    if (j < kNx)
      xd(j).d = 0.0;
    else
      ud(j - kNx).d = 0.0;
  }
  for (int i = 0; i < kNx; ++i) f(i) = fd(i).v;
}

Discretization::Discretization(const models::Rocket6DoF& model, int K, int rk4_substeps,
                               VelocityFrame frame)
    : model_(model), frame_(frame), K_(K), substeps_(rk4_substeps) {
  if (K < 2) throw std::invalid_argument("Discretization: K = " + std::to_string(K) + " < 2");
  if (rk4_substeps < 1)
    throw std::invalid_argument("Discretization: rk4_substeps = " + std::to_string(rk4_substeps) +
                                " < 1");
  const auto n = static_cast<std::size_t>(K - 1);
  A_.assign(n, StateMatrix::Zero());
  Bm_.assign(n, InputMatrix::Zero());
  Bp_.assign(n, InputMatrix::Zero());
  S_.assign(n, StateVector::Zero());
  z_.assign(n, StateVector::Zero());
  x_end_.assign(n, StateVector::Zero());
  v_.setZero();
}

double Discretization::compute(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                               double sigma) noexcept {
  if (X.rows() != kNx || X.cols() != K_ || U.rows() != kNu || U.cols() != K_ ||
      !std::isfinite(sigma))
    return std::numeric_limits<double>::infinity();
  const double dtau = 1.0 / static_cast<double>(K_ - 1);
  double defect = 0.0;
  StateVector f;
  StateMatrix f_x;
  InputMatrix f_u;
  for (int k = 0; k + 1 < K_; ++k) {
    const double tau_k = static_cast<double>(k) * dtau;
    const double tau_kp1 = tau_k + dtau;
    const InputVector u_k = U.col(k);
    const InputVector u_kp1 = U.col(k + 1);
    // method.md §10, first-order hold: the CURRENT input carries (τ_{k+1} − τ)/Δτ and the
    // NEXT one (τ − τ_k)/Δτ (swapping them is the classic convergence-breaking bug).
    auto rhs = [&](double tau, const Augmented& v, Augmented& dv) {
      const double lm = (tau_kp1 - tau) / dtau;
      const double lp = (tau - tau_k) / dtau;
      const InputVector u = lm * u_k + lp * u_kp1;
      const StateVector x = v.head<kNx>();
      rocket_jacobians(model_, frame_, x, u, f, f_x, f_u);
      const StateMatrix A = sigma * f_x;
      const InputMatrix B = sigma * f_u;
      dv.head<kNx>() = sigma * f;
      Eigen::Map<const Eigen::Matrix<double, kNx, kSens>> M(v.data() + kNx);
      Eigen::Map<Eigen::Matrix<double, kNx, kSens>> dM(dv.data() + kNx);
      dM.noalias() = A * M;
      dM.middleCols<kNu>(kNx) += lm * B;
      dM.middleCols<kNu>(kNx + kNu) += lp * B;
      dM.col(kSens - 1) += f;  // ∂(σ f)/∂σ
    };
    v_.setZero();
    v_.head<kNx>() = X.col(k);
    Eigen::Map<Eigen::Matrix<double, kNx, kSens>> M(v_.data() + kNx);
    M.leftCols<kNx>().setIdentity();
    const auto r = rk4_aug_.integrate(rhs, tau_k, tau_kp1, v_, dtau / substeps_);
    if (r.status != math::IntegratorStatus::Success) return std::numeric_limits<double>::infinity();
    const auto kk = static_cast<std::size_t>(k);
    x_end_[kk] = v_.head<kNx>();
    A_[kk] = M.leftCols<kNx>();
    Bm_[kk] = M.middleCols<kNu>(kNx);
    Bp_[kk] = M.middleCols<kNu>(kNx + kNu);
    S_[kk] = M.col(kSens - 1);
    z_[kk] = x_end_[kk] - A_[kk] * X.col(k) - Bm_[kk] * u_k - Bp_[kk] * u_kp1 - S_[kk] * sigma;
    defect = std::max(defect, (x_end_[kk] - X.col(k + 1)).cwiseAbs().maxCoeff());
  }
  return defect;
}

StateVector Discretization::propagate(const StateVector& x_k, const InputVector& u_k,
                                      const InputVector& u_kp1, double sigma) noexcept {
  const double dtau = 1.0 / static_cast<double>(K_ - 1);
  // Local time s ∈ [0, Δτ] on the interval: λ⁻ = 1 − s/Δτ on u_k, λ⁺ = s/Δτ on u_{k+1}.
  auto rhs = [&](double s, const StateVector& x, StateVector& dx) {
    const double lp = s / dtau;
    const InputVector u = (1.0 - lp) * u_k + lp * u_kp1;
    dynamics_in(model_, frame_, x, u, dx);
    dx *= sigma;
  };
  StateVector x = x_k;
  const auto r = rk4_x_.integrate(rhs, 0.0, dtau, x, dtau / substeps_);
  if (r.status != math::IntegratorStatus::Success)
    x.setConstant(std::numeric_limits<double>::quiet_NaN());
  return x;
}

double Discretization::defect(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                              double sigma) noexcept {
  if (X.rows() != kNx || X.cols() != K_ || U.rows() != kNu || U.cols() != K_)
    return std::numeric_limits<double>::infinity();
  double d = 0.0;
  for (int k = 0; k + 1 < K_; ++k) {
    const StateVector x1 = propagate(X.col(k), U.col(k), U.col(k + 1), sigma);
    if (!x1.allFinite()) return std::numeric_limits<double>::infinity();
    d = std::max(d, (x1 - X.col(k + 1)).cwiseAbs().maxCoeff());
  }
  return d;
}

}  // namespace hoclbf::scvx
