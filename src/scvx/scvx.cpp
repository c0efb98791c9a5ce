// SCvx for free-final-time 6-DoF powered landing (docs/method.md §10, docs/scvx.md §3–§4).
//
// Decision vector of the per-iteration SOCP (n = 17K + 1 + 28(K − 1)):
//   [x_0 u_0 | x_1 u_1 | … | x_{K−1} u_{K−1} | σ | ν⁺_0 … ν⁺_{K−2} | ν⁻_0 … ν⁻_{K−2}]
// with ν = ν⁺ − ν⁻, ν± ≥ 0, so ‖ν‖₁ = Σ(ν⁺ + ν⁻) at the optimum.
// Objective ½zᵀPz + qᵀz:
//   w_trust Σ_k ‖[x_k − x̄_k; u_k − ū_k]‖² + w_trust_sigma (σ − σ̄)² + w_virtual Σ(ν⁺ + ν⁻)
//   + w_time σ  (minimum time)   or   − w_fuel m_{K−1}  (minimum fuel).
// The squared per-node trust region ‖[Δx_k; Δu_k]‖² ≤ η_k with w_trust Σ η_k in the cost is
// written directly as the quadratic term (η_k = ‖·‖² at the optimum), which the conic solver
// handles natively: P is constant, only q moves with the reference.
// Rows (Az + s = b): zero cone = x_0 = x(0), imposed x_{K−1} entries, dynamics;
// nonnegative = m_k ≥ m_dry, linearised ‖T_k‖ ≥ T_min, σ bounds, ν± ≥ 0;
// SOCs per node = glide slope, ‖ω‖ ≤ ω_max, ‖T‖ ≤ T_max, gimbal, (tilt).
#include "hoclbf/scvx/scvx.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace hoclbf::scvx {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& why) {
  throw std::invalid_argument(field + " = " + value + ": " + why);
}

}  // namespace

// ---- cases and validation ---------------------------------------------------------------

LandingProblem szmuk_case() {
  LandingProblem p;
  p.name = "szmuk";
  const Eigen::Vector4d upright(1.0, 0.0, 0.0, 0.0);
  p.x_initial = models::Rocket6DoF::make_state(p.vehicle.m_wet, {4.0, 0.0, 4.0}, {-1.0, -2.0, 0.0},
                                               upright, Eigen::Vector3d::Zero());
  p.x_final = models::Rocket6DoF::make_state(p.vehicle.m_dry, Eigen::Vector3d::Zero(),
                                             {0.0, 0.0, -0.1}, upright, Eigen::Vector3d::Zero());
  p.t_f_guess = 3.0;
  return p;
}

LandingProblem paper60_case() {
  LandingProblem p = szmuk_case();
  p.name = "paper60";
  p.vehicle.glide_slope = 60.0 * std::numbers::pi / 180.0;
  p.x_initial.segment<3>(models::Rocket6DoF::kPosition) = Eigen::Vector3d(3.0, 3.0, 4.0);
  // The same start as scenarios/rocket_high_velocity_60deg.toml, so the two compare directly.
  p.x_initial.segment<3>(models::Rocket6DoF::kVelocity) = Eigen::Vector3d(0.0, 0.0, -1.5);
  return p;
}

void validate(const LandingProblem& p) {
  models::validate(p.vehicle);
  for (int i = 0; i < kNx; ++i) {
    if (!std::isfinite(p.x_initial(i)))
      fail("LandingProblem.x_initial(" + std::to_string(i) + ")", num(p.x_initial(i)),
           "must be finite");
    if (!std::isfinite(p.x_final(i)))
      fail("LandingProblem.x_final(" + std::to_string(i) + ")", num(p.x_final(i)),
           "must be finite");
  }
  const double m0 = p.x_initial(models::Rocket6DoF::kMass);
  if (!(m0 > p.vehicle.m_dry))
    fail("LandingProblem.x_initial(0) (mass)", num(m0),
         "must be > vehicle.m_dry = " + num(p.vehicle.m_dry));
  const double qn = p.x_initial.segment<4>(models::Rocket6DoF::kAttitude).norm();
  if (std::abs(qn - 1.0) > 1e-9)
    fail("LandingProblem.x_initial(7..10) (attitude)", "norm " + num(qn),
         "must be a unit quaternion");
  bool q_final_fixed = true;
  for (int i = 0; i < 4; ++i) q_final_fixed &= p.final_fixed[7 + i];
  if (q_final_fixed) {
    const double qf = p.x_final.segment<4>(models::Rocket6DoF::kAttitude).norm();
    if (std::abs(qf - 1.0) > 1e-9)
      fail("LandingProblem.x_final(7..10) (attitude)", "norm " + num(qf),
           "must be a unit quaternion");
  }
  if (!(p.tilt_max > 0.0 && std::isfinite(p.tilt_max)))
    fail("LandingProblem.tilt_max", num(p.tilt_max), "must be > 0 rad");
  if (!(p.t_f_guess > 0.0 && std::isfinite(p.t_f_guess)))
    fail("LandingProblem.t_f_guess", num(p.t_f_guess), "must be > 0");
}

void validate(const Settings& s) {
  if (s.K < 3) fail("Settings.K", std::to_string(s.K), "must be >= 3");
  const auto positive = [](const char* field, double v) {
    if (!(v > 0.0 && std::isfinite(v)))
      fail(std::string("Settings.") + field, num(v), "must be > 0");
  };
  const auto nonneg = [](const char* field, double v) {
    if (!(v >= 0.0 && std::isfinite(v)))
      fail(std::string("Settings.") + field, num(v), "must be >= 0");
  };
  nonneg("w_time", s.w_time);
  nonneg("w_fuel", s.w_fuel);
  positive("w_virtual", s.w_virtual);
  positive("w_trust", s.w_trust);
  positive("w_trust_sigma", s.w_trust_sigma);
  positive("nu_tol", s.nu_tol);
  positive("delta_tol", s.delta_tol);
  positive("sigma_min", s.sigma_min);
  if (!(s.sigma_max > s.sigma_min && std::isfinite(s.sigma_max)))
    fail("Settings.sigma_max", num(s.sigma_max),
         "must be finite and > sigma_min = " + num(s.sigma_min));
  if (s.max_iterations < 1)
    fail("Settings.max_iterations", std::to_string(s.max_iterations), "must be >= 1");
  if (s.rk4_substeps < 1)
    fail("Settings.rk4_substeps", std::to_string(s.rk4_substeps), "must be >= 1");
  // The adaptive trust-region parameters are checked whichever mode is selected, so a
  // scenario file that switches modes never meets a latent bad value.
  const auto finite = [](const char* field, double v) {
    if (!std::isfinite(v)) fail(std::string("Settings.") + field, num(v), "must be finite");
  };
  finite("rho0", s.rho0);
  if (!(s.rho1 > s.rho0 && std::isfinite(s.rho1)))
    fail("Settings.rho1", num(s.rho1), "must be finite and > rho0 = " + num(s.rho0));
  if (!(s.rho2 > s.rho1 && std::isfinite(s.rho2)))
    fail("Settings.rho2", num(s.rho2), "must be finite and > rho1 = " + num(s.rho1));
  if (!(s.tr_shrink > 1.0 && std::isfinite(s.tr_shrink)))
    fail("Settings.tr_shrink", num(s.tr_shrink), "must be > 1");
  if (!(s.tr_grow >= 1.0 && std::isfinite(s.tr_grow)))
    fail("Settings.tr_grow", num(s.tr_grow), "must be >= 1");
  positive("tr_radius_min", s.tr_radius_min);
  if (!(s.tr_radius_max >= s.tr_radius_min && std::isfinite(s.tr_radius_max)))
    fail("Settings.tr_radius_max", num(s.tr_radius_max),
         "must be finite and >= tr_radius_min = " + num(s.tr_radius_min));
  if (!(s.tr_radius0 >= s.tr_radius_min && s.tr_radius0 <= s.tr_radius_max))
    fail("Settings.tr_radius0", num(s.tr_radius0),
         "must lie in [tr_radius_min, tr_radius_max] = [" + num(s.tr_radius_min) + ", " +
             num(s.tr_radius_max) + "]");
  positive("cost_tol", s.cost_tol);
}

std::string_view to_string(TrustRegion trust_region) {
  switch (trust_region) {
    case TrustRegion::Penalty:
      return "penalty";
    case TrustRegion::Adaptive:
      return "adaptive";
    case TrustRegion::AdaptiveRadius:
      return "adaptive_radius";
  }
  return "penalty";
}

std::string_view to_string(Status status) {
  switch (status) {
    case Status::Unsolved:
      return "unsolved";
    case Status::Converged:
      return "converged";
    case Status::MaxIterations:
      return "max_iterations";
    case Status::SocpFailed:
      return "socp_failed";
    case Status::DiscretisationFailed:
      return "discretisation_failed";
  }
  return "unsolved";
}

// ---- the solver -------------------------------------------------------------------------

struct Solver::Impl {
  LandingProblem problem;
  Settings settings;
  models::Rocket6DoF model;
  std::unique_ptr<Discretization> disc;
  conic::Solver socp_solver;
  conic::Problem socp;  // pattern + the values of the last update (for dumps)
  std::function<void(const IterationInfo&)> callback;
  Result result;

  int K = 0, n = 0, m = 0;
  // Variable offsets.
  int ix(int k) const { return 17 * k; }
  int iu(int k) const { return 17 * k + kNx; }
  int isigma() const { return 17 * K; }
  int inup(int k) const { return 17 * K + 1 + kNx * k; }
  int inum(int k) const { return 17 * K + 1 + kNx * (K - 1) + kNx * k; }

  // Positions in A's valuePtr of the entries rewritten every iteration.
  std::vector<int> pos_A, pos_Bm, pos_Bp, pos_S;  // per interval, column-major blocks
  std::vector<int> pos_tmin;                      // per node, 3 entries
  int row_dyn = 0;                                // first dynamics row (b = z_k)
  // Adaptive trust region: the two σ rows and the first row of the per-node SOC(18)s; the
  // radius enters b only, so the pattern never changes.
  bool adaptive = false;  // ρ test on (Adaptive, AdaptiveRadius)
  bool hard = false;      // radius as cones (AdaptiveRadius), else as the penalty weight
  std::vector<double> P_values;
  int row_tr_sigma = -1, row_tr = -1;
  double radius = 0.0, sigma_scale = 1.0;
  std::vector<double> A_values, b_values, q_values;
  Eigen::VectorXd q_base;  // the constant part of q
  StateVector x0_f, xf_f;  // boundary values in the convexification coordinates
  // 1/s and 1/s² of the (x, u) entries: trust region and ν are measured in scaled units.
  Eigen::Matrix<double, kNx + kNu, 1> inv_scale, inv_scale2;

  // Reference (previous iterate) and the current iterate.
  Eigen::MatrixXd X_ref, U_ref, X_new, U_new;
  double sigma_ref = 0.0;

  Impl() : model() {}

  void build();
  void write_iteration_data();
  void write_trust_region();
  double objective(const Eigen::MatrixXd& X, double sigma) const;
  double nonlinear_penalty(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U, double sigma,
                           double& defect_inf) noexcept;
  void extract(const Eigen::VectorXd& z, double& nu1, double& trust, double& sigma_new);
  const Result& run(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0, double sigma0) noexcept;
};

void Solver::Impl::build() {
  const auto& par = problem.vehicle;
  K = settings.K;
  x0_f = to_frame(settings.velocity_frame, problem.x_initial);
  xf_f = to_frame(settings.velocity_frame, problem.x_final);
  inv_scale.setOnes();
  if (settings.scale_trust_region) {
    // SCpp-style nondimensionalisation (docs/scvx.md §3): lengths by the distance to the
    // landing site, mass by m(0), thrust by their product; attitude and rate unscaled.
    const double M = problem.x_initial(models::Rocket6DoF::kMass);
    const double L = std::max(
        1e-6,
        (problem.x_initial - problem.x_final).segment<3>(models::Rocket6DoF::kPosition).norm());
    inv_scale(models::Rocket6DoF::kMass) = 1.0 / M;
    inv_scale.segment<6>(models::Rocket6DoF::kPosition).setConstant(1.0 / L);
    inv_scale.tail<kNu>().setConstant(1.0 / (M * L));
  }
  inv_scale2 = inv_scale.cwiseAbs2();
  n = 17 * K + 1 + 2 * kNx * (K - 1);

  using Triplet = Eigen::Triplet<double, int>;
  std::vector<Triplet> trip;
  std::vector<double> b;
  trip.reserve(static_cast<std::size_t>(K) * 400);
  std::vector<conic::Cone> cones;
  int row = 0;
  // Dynamic entries are recorded by triplet index and mapped to CSC positions below.
  std::vector<int> tid_A, tid_Bm, tid_Bp, tid_S, tid_tmin;
  auto add = [&](int r, int c, double v) {
    trip.emplace_back(r, c, v);
    return static_cast<int>(trip.size()) - 1;
  };

  // Zero cone: initial state, imposed final entries, dynamics (method.md §10).
  for (int i = 0; i < kNx; ++i) {
    add(row, ix(0) + i, 1.0);
    b.push_back(x0_f(i));
    ++row;
  }
  for (int i = 0; i < kNx; ++i) {
    if (!problem.final_fixed[static_cast<std::size_t>(i)]) continue;
    add(row, ix(K - 1) + i, 1.0);
    b.push_back(xf_f(i));
    ++row;
  }
  row_dyn = row;
  // x_{k+1} − A_k x_k − B⁻_k u_k − B⁺_k u_{k+1} − Σ_k σ − ν⁺_k + ν⁻_k = z_k
  for (int k = 0; k + 1 < K; ++k) {
    for (int i = 0; i < kNx; ++i) {
      const int r = row + i;
      add(r, ix(k + 1) + i, 1.0);
      add(r, inup(k) + i, -1.0);
      add(r, inum(k) + i, 1.0);
      b.push_back(0.0);
    }
    // Dense blocks: every entry stays in the pattern even when it is zero at this reference.
    for (int j = 0; j < kNx; ++j)
      for (int i = 0; i < kNx; ++i) tid_A.push_back(add(row + i, ix(k) + j, 0.0));
    for (int j = 0; j < kNu; ++j)
      for (int i = 0; i < kNx; ++i) tid_Bm.push_back(add(row + i, iu(k) + j, 0.0));
    for (int j = 0; j < kNu; ++j)
      for (int i = 0; i < kNx; ++i) tid_Bp.push_back(add(row + i, iu(k + 1) + j, 0.0));
    for (int i = 0; i < kNx; ++i) tid_S.push_back(add(row + i, isigma(), 0.0));
    row += kNx;
  }
  cones.push_back({conic::ConeType::Zero, row});

  // Nonnegative orthant.
  const int nonneg_start = row;
  for (int k = 0; k < K; ++k) {  // m_k ≥ m_dry
    add(row++, ix(k) + models::Rocket6DoF::kMass, -1.0);
    b.push_back(-par.m_dry);
  }
  for (int k = 0; k < K; ++k) {  // ûᵀ u_k ≥ T_min, û = ū_k/‖ū_k‖ (the linearised ‖T‖ ≥ T_min)
    for (int j = 0; j < kNu; ++j) tid_tmin.push_back(add(row, iu(k) + j, 0.0));
    b.push_back(-par.T_min);
    ++row;
  }
  add(row++, isigma(), -1.0);  // σ ≥ σ_min
  b.push_back(-settings.sigma_min);
  add(row++, isigma(), 1.0);  // σ ≤ σ_max
  b.push_back(settings.sigma_max);
  adaptive = settings.trust_region != TrustRegion::Penalty;
  hard = settings.trust_region == TrustRegion::AdaptiveRadius;
  radius = adaptive ? settings.tr_radius0 : 1.0;
  if (hard) {
    // |σ − σ̄| ≤ r·σ_s: σ ≤ σ̄ + r σ_s and −σ ≤ r σ_s − σ̄ (b written per iteration).
    sigma_scale = problem.t_f_guess;
    row_tr_sigma = row;
    add(row++, isigma(), 1.0);
    b.push_back(0.0);
    add(row++, isigma(), -1.0);
    b.push_back(0.0);
  }
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < kNx; ++i) {
      add(row++, inup(k) + i, -1.0);
      b.push_back(0.0);
      add(row++, inum(k) + i, -1.0);
      b.push_back(0.0);
    }
  cones.push_back({conic::ConeType::Nonnegative, row - nonneg_start});

  // Second-order cones, per node.
  const bool glide = par.glide_slope < std::numbers::pi / 2.0;
  const double tan_gs = glide ? std::tan(par.glide_slope) : 0.0;
  bool r_final_fixed = true;
  for (int i = 0; i < 3; ++i)
    r_final_fixed &=
        problem.final_fixed[static_cast<std::size_t>(models::Rocket6DoF::kPosition + i)];
  const Eigen::Vector3d r_f = problem.x_final.segment<3>(models::Rocket6DoF::kPosition);
  const bool tilt = problem.tilt_max < std::numbers::pi / 2.0;
  const double tilt_bound = std::sqrt((1.0 - std::cos(problem.tilt_max)) / 2.0);
  const double tan_gimbal = std::tan(par.gimbal_max);
  for (int k = 0; k < K; ++k) {
    const int r0 = ix(k) + models::Rocket6DoF::kPosition;
    // Glide slope ‖(r − r_f)_xy‖ ≤ tan γ (r − r_f)_z (method.md §8.2). At an imposed landing
    // site the last node sits on the apex (s = 0, no interior): it is left out there.
    if (glide && !(k == K - 1 && r_final_fixed)) {
      add(row, r0 + 2, -tan_gs);
      b.push_back(-tan_gs * r_f(2));
      add(row + 1, r0 + 0, -1.0);
      b.push_back(-r_f(0));
      add(row + 2, r0 + 1, -1.0);
      b.push_back(-r_f(1));
      row += 3;
      cones.push_back({conic::ConeType::SecondOrder, 3});
    }
    // ‖ω‖ ≤ ω_max
    b.push_back(par.omega_max);
    for (int i = 0; i < 3; ++i) {
      add(row + 1 + i, ix(k) + models::Rocket6DoF::kRate + i, -1.0);
      b.push_back(0.0);
    }
    row += 4;
    cones.push_back({conic::ConeType::SecondOrder, 4});
    // ‖T‖ ≤ T_max
    b.push_back(par.T_max);
    for (int i = 0; i < 3; ++i) {
      add(row + 1 + i, iu(k) + i, -1.0);
      b.push_back(0.0);
    }
    row += 4;
    cones.push_back({conic::ConeType::SecondOrder, 4});
    // Gimbal cos δ‖T‖ ≤ T_z ⇔ ‖T_xy‖ ≤ tan δ T_z (method.md §8.3)
    add(row, iu(k) + 2, -tan_gimbal);
    b.push_back(0.0);
    add(row + 1, iu(k) + 0, -1.0);
    b.push_back(0.0);
    add(row + 2, iu(k) + 1, -1.0);
    b.push_back(0.0);
    row += 3;
    cones.push_back({conic::ConeType::SecondOrder, 3});
    // Tilt cos θ = 1 − 2(q₁² + q₂²) ≥ cos θ_max ⇔ ‖(q₁, q₂)‖ ≤ √((1 − cos θ_max)/2)
    if (tilt) {
      b.push_back(tilt_bound);
      add(row + 1, ix(k) + models::Rocket6DoF::kAttitude + 1, -1.0);
      b.push_back(0.0);
      add(row + 2, ix(k) + models::Rocket6DoF::kAttitude + 2, -1.0);
      b.push_back(0.0);
      row += 3;
      cones.push_back({conic::ConeType::SecondOrder, 3});
    }
  }
  if (hard) {
    // Per-node trust region ‖S⁻¹[x_k − x̄_k; u_k − ū_k]‖₂ ≤ r as SOC(18):
    // s = (r, S⁻¹x̄_k − S⁻¹x_k, S⁻¹ū_k − S⁻¹u_k), i.e. A = +S⁻¹ on (x_k, u_k).
    row_tr = row;
    for (int k = 0; k < K; ++k) {
      b.push_back(0.0);
      for (int i = 0; i < kNx + kNu; ++i) {
        add(row + 1 + i, ix(k) + i, inv_scale(i));
        b.push_back(0.0);
      }
      row += 1 + kNx + kNu;
      cones.push_back({conic::ConeType::SecondOrder, 1 + kNx + kNu});
    }
  }
  m = row;

  // A, and the map triplet index → CSC position (a twin matrix carries the indices).
  socp.A.resize(m, n);
  socp.A.setFromTriplets(trip.begin(), trip.end());
  socp.A.makeCompressed();
  std::vector<Triplet> ids;
  ids.reserve(trip.size());
  for (std::size_t t = 0; t < trip.size(); ++t)
    ids.emplace_back(trip[t].row(), trip[t].col(), static_cast<double>(t + 1));
  conic::SparseMatrix twin(m, n);
  twin.setFromTriplets(ids.begin(), ids.end());
  twin.makeCompressed();
  std::vector<int> pos_of(trip.size(), -1);
  for (int p = 0; p < twin.nonZeros(); ++p)
    pos_of[static_cast<std::size_t>(twin.valuePtr()[p]) - 1] = p;
  const auto map = [&](const std::vector<int>& tids, std::vector<int>& pos) {
    pos.resize(tids.size());
    for (std::size_t i = 0; i < tids.size(); ++i)
      pos[i] = pos_of[static_cast<std::size_t>(tids[i])];
  };
  map(tid_A, pos_A);
  map(tid_Bm, pos_Bm);
  map(tid_Bp, pos_Bp);
  map(tid_S, pos_S);
  map(tid_tmin, pos_tmin);

  socp.b = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  socp.cones = cones;

  // P: diagonal, constant; the penalised trust region only (the adaptive one is a cone).
  std::vector<Triplet> ptrip;
  if (!hard) {
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < kNx + kNu; ++i)
        ptrip.emplace_back(ix(k) + i, ix(k) + i, 2.0 * settings.w_trust / radius * inv_scale2(i));
    ptrip.emplace_back(isigma(), isigma(), 2.0 * settings.w_trust_sigma / radius);
  }
  socp.P.resize(n, n);
  socp.P.setFromTriplets(ptrip.begin(), ptrip.end());
  socp.P.makeCompressed();
  P_values.assign(socp.P.valuePtr(), socp.P.valuePtr() + socp.P.nonZeros());

  q_base = Eigen::VectorXd::Zero(n);
  if (settings.objective == Objective::MinimumTime)
    q_base(isigma()) = settings.w_time;
  else
    q_base(ix(K - 1) + models::Rocket6DoF::kMass) = -settings.w_fuel;
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < kNx; ++i) {
      q_base(inup(k) + i) = settings.w_virtual * inv_scale(i);
      q_base(inum(k) + i) = settings.w_virtual * inv_scale(i);
    }
  socp.q = q_base;

  A_values.assign(socp.A.valuePtr(), socp.A.valuePtr() + socp.A.nonZeros());
  b_values.assign(socp.b.data(), socp.b.data() + m);
  q_values.assign(q_base.data(), q_base.data() + n);

  // Placeholder values for setup: a reference at the initial guess keeps the first
  // factorisation pattern-identical to every later one.
  X_ref.resize(kNx, K);
  U_ref.resize(kNu, K);
  X_new.resize(kNx, K);
  U_new.resize(kNu, K);
}

void Solver::Impl::write_iteration_data() {
  const Discretization& D = *disc;
  for (int k = 0; k + 1 < K; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const StateMatrix& Ak = D.A(k);
    const InputMatrix& Bmk = D.Bm(k);
    const InputMatrix& Bpk = D.Bp(k);
    const StateVector& Sk = D.S(k);
    for (int j = 0; j < kNx; ++j)
      for (int i = 0; i < kNx; ++i)
        A_values[static_cast<std::size_t>(
            pos_A[kk * kNx * kNx + static_cast<std::size_t>(j * kNx + i)])] = -Ak(i, j);
    for (int j = 0; j < kNu; ++j)
      for (int i = 0; i < kNx; ++i) {
        const auto t = kk * kNx * kNu + static_cast<std::size_t>(j * kNx + i);
        A_values[static_cast<std::size_t>(pos_Bm[t])] = -Bmk(i, j);
        A_values[static_cast<std::size_t>(pos_Bp[t])] = -Bpk(i, j);
      }
    for (int i = 0; i < kNx; ++i) {
      A_values[static_cast<std::size_t>(pos_S[kk * kNx + static_cast<std::size_t>(i)])] = -Sk(i);
      b_values[static_cast<std::size_t>(row_dyn + k * kNx + i)] = D.z(k)(i);
    }
  }
  // Linearised minimum thrust about ū_k (Szmuk & Açıkmeşe 2018): ûᵀu_k ≥ T_min.
  for (int k = 0; k < K; ++k) {
    Eigen::Vector3d u_hat = U_ref.col(k);
    const double norm = u_hat.norm();
    u_hat = norm > 1e-9 ? Eigen::Vector3d(u_hat / norm) : Eigen::Vector3d::UnitZ();
    for (int j = 0; j < kNu; ++j)
      A_values[static_cast<std::size_t>(pos_tmin[static_cast<std::size_t>(3 * k + j)])] = -u_hat(j);
  }
}

void Solver::Impl::write_trust_region() {
  for (int i = 0; i < n; ++i) q_values[static_cast<std::size_t>(i)] = q_base(i);
  if (!hard) {
    // Penalised trust region about the reference, w‖z − z̄‖² = w zᵀz − 2w z̄ᵀz + const, with
    // w = w_trust/r (Adaptive: a step ∝ r; Penalty: r = 1 throughout).
    const double w = settings.w_trust / radius, ws = settings.w_trust_sigma / radius;
    for (int k = 0; k < K; ++k) {
      for (int i = 0; i < kNx; ++i)
        q_values[static_cast<std::size_t>(ix(k) + i)] += -2.0 * w * inv_scale2(i) * X_ref(i, k);
      for (int i = 0; i < kNu; ++i)
        q_values[static_cast<std::size_t>(iu(k) + i)] +=
            -2.0 * w * inv_scale2(kNx + i) * U_ref(i, k);
    }
    q_values[static_cast<std::size_t>(isigma())] += -2.0 * ws * sigma_ref;
    // P is diagonal over (x_k, u_k)_k then σ: CSC value order = variable order.
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < kNx + kNu; ++i)
        P_values[static_cast<std::size_t>(17 * k + i)] = 2.0 * w * inv_scale2(i);
    P_values[static_cast<std::size_t>(17 * K)] = 2.0 * ws;
    return;
  }
  const double rs = radius * sigma_scale;
  b_values[static_cast<std::size_t>(row_tr_sigma)] = sigma_ref + rs;
  b_values[static_cast<std::size_t>(row_tr_sigma + 1)] = rs - sigma_ref;
  for (int k = 0; k < K; ++k) {
    auto at = static_cast<std::size_t>(row_tr + k * (1 + kNx + kNu));
    b_values[at++] = radius;
    for (int i = 0; i < kNx; ++i) b_values[at++] = inv_scale(i) * X_ref(i, k);
    for (int i = 0; i < kNu; ++i) b_values[at++] = inv_scale(kNx + i) * U_ref(i, k);
  }
}

// The original objective of the SOCP without penalties (docs/scvx.md §3).
double Solver::Impl::objective(const Eigen::MatrixXd& X, double sigma) const {
  return settings.objective == Objective::MinimumTime
             ? settings.w_time * sigma
             : -settings.w_fuel * X(models::Rocket6DoF::kMass, K - 1);
}

// Σ_k ‖S⁻¹(x_{k+1} − F(x_k, u_k, u_{k+1}, σ))‖₁: the nonlinear counterpart of the scaled
// ‖ν‖₁ (Mao, Szmuk & Açıkmeşe 2016: the virtual control is the linearised defect). The other
// constraints need no penalty: the convex ones hold exactly, and ûᵀT ≥ T_min implies
// ‖T‖ ≥ T_min. +∞ on a non-finite value. Allocation-free.
double Solver::Impl::nonlinear_penalty(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                                       double sigma, double& defect_inf) noexcept {
  double sum = 0.0;
  defect_inf = 0.0;
  for (int k = 0; k + 1 < K; ++k) {
    const StateVector d = X.col(k + 1) - disc->propagate(X.col(k), U.col(k), U.col(k + 1), sigma);
    sum += d.cwiseAbs().dot(inv_scale.head<kNx>());
    defect_inf = std::max(defect_inf, d.lpNorm<Eigen::Infinity>());
  }
  if (!std::isfinite(sum)) defect_inf = sum = std::numeric_limits<double>::infinity();
  return sum;
}

void Solver::Impl::extract(const Eigen::VectorXd& z, double& nu1, double& trust,
                           double& sigma_new) {
  trust = 0.0;
  for (int k = 0; k < K; ++k) {
    X_new.col(k) = z.segment<kNx>(ix(k));
    U_new.col(k) = z.segment<kNu>(iu(k));
    trust += (X_new.col(k) - X_ref.col(k)).cwiseAbs2().dot(inv_scale2.head<kNx>()) +
             (U_new.col(k) - U_ref.col(k)).cwiseAbs2().dot(inv_scale2.tail<kNu>());
  }
  sigma_new = z(isigma());
  nu1 = 0.0;
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < kNx; ++i) {
      const double nu = z(inup(k) + i) - z(inum(k) + i);
      result.nu(i, k) = nu;
      nu1 += std::abs(nu) * inv_scale(i);
    }
}

const Result& Solver::Impl::run(const Eigen::MatrixXd& X0, const Eigen::MatrixXd& U0,
                                double sigma0) noexcept {
  Result& r = result;
  const auto t_start = Clock::now();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.status = Status::Unsolved;
  r.iterations = 0;
  r.rejected_steps = 0;
  r.history.clear();
  r.discretisation_time_s = 0.0;
  r.socp_time_s = 0.0;
  r.nu_norm1 = r.trust_sum = r.defect = nan;  // no iterate yet
  r.last_socp_status = conic::Status::Unsolved;
  if (X0.rows() != kNx || X0.cols() != K || U0.rows() != kNu || U0.cols() != K || !X0.allFinite() ||
      !U0.allFinite() || !(sigma0 > 0.0)) {
    r.status = Status::DiscretisationFailed;
    r.total_time_s = seconds_since(t_start);
    return r;
  }
  if (&X0 != &X_ref) X_ref = X0;
  if (&U0 != &U_ref) U_ref = U0;
  sigma_ref = sigma0;
  radius = settings.tr_radius0;
  const double m0 = problem.x_initial(models::Rocket6DoF::kMass);
  const auto physical_cost = [&](const Eigen::MatrixXd& X, double sigma) {
    return settings.objective == Objective::MinimumTime ? sigma : m0 - X(0, K - 1);
  };
  // The reference's discretisation stays valid after a rejected step (Adaptive): the same
  // reference is re-solved with a smaller radius, without integrating it again.
  bool discretised = false;
  double J_ref = 0.0;  // penalised nonlinear cost of the reference (Adaptive)
  // The ρ rule starts once an iterate is dynamically feasible (‖ν‖₁ < nu_tol): before, the
  // merit is dominated by w_virtual × the defect of the straight-line guess and the rule
  // shrinks the region until progress stalls (docs/scvx.md §3.1), so those steps are all
  // taken with the initial radius, as Penalty does.
  bool rho_rule = false;
  for (int it = 1; it <= settings.max_iterations; ++it) {
    IterationInfo info;
    info.iteration = it;
    auto t0 = Clock::now();
    if (!discretised) {
      const double ref_defect = disc->compute(X_ref, U_ref, sigma_ref);
      if (!std::isfinite(ref_defect)) {
        info.discretisation_time_s = seconds_since(t0);
        r.discretisation_time_s += info.discretisation_time_s;
        r.status = Status::DiscretisationFailed;
        break;
      }
      write_iteration_data();
      socp_solver.update_A(A_values);
      if (adaptive) {
        // J(x̄) from the propagation compute() has just done (same RK4 grid as propagate).
        double pen = 0.0;
        for (int k = 0; k + 1 < K; ++k)
          pen += (X_ref.col(k + 1) - disc->propagated(k)).cwiseAbs().dot(inv_scale.head<kNx>());
        J_ref = objective(X_ref, sigma_ref) + settings.w_virtual * pen;
      }
      discretised = adaptive;  // Penalty: every iteration moves the reference
    }
    write_trust_region();
    if (adaptive) info.trust_radius = radius;
    if (adaptive && !hard) socp_solver.update_P(P_values);
    info.discretisation_time_s = seconds_since(t0);
    r.discretisation_time_s += info.discretisation_time_s;
    socp_solver.update_b(b_values);
    socp_solver.update_q(q_values);
    t0 = Clock::now();
    const conic::Result& sr = socp_solver.solve();
    info.socp_time_s = seconds_since(t0);
    r.socp_time_s += info.socp_time_s;
    info.socp_status = sr.status;
    info.socp_iterations = sr.iterations;
    r.last_socp_status = sr.status;
    r.iterations = it;
    if (!conic::is_solved(sr.status)) {
      // No new iterate: its numbers are undefined (null in JSON); the previous one is kept.
      info.cost = info.socp_objective = info.nu_norm1 = info.trust_sum = nan;
      info.sigma = info.delta_sigma = info.defect = nan;
      info.accepted = false;
      r.status = Status::SocpFailed;
      r.history.push_back(info);
      if (callback) callback(info);
      break;
    }
    double nu1 = 0.0, trust = 0.0, sigma_new = 0.0;
    extract(sr.x, nu1, trust, sigma_new);
    info.nu_norm1 = nu1;
    info.trust_sum = trust;
    info.sigma = sigma_new;
    info.delta_sigma = sigma_new - sigma_ref;
    info.socp_objective = sr.objective;
    info.cost = physical_cost(X_new, sigma_new);
    t0 = Clock::now();
    bool converged = false;
    if (!adaptive) {
      X_ref.swap(X_new);
      U_ref.swap(U_new);
      sigma_ref = sigma_new;
      info.defect = disc->defect(X_ref, U_ref, sigma_ref);
      converged = nu1 < settings.nu_tol && trust < settings.delta_tol;
    } else {
      // SCvx trust-region update (docs/scvx.md §3.1): ρ = ΔJ/ΔL with ΔL = J(x̄) − L(x) the
      // decrease the convex model predicts and ΔJ = J(x̄) − J(x) the one the nonlinear
      // dynamics deliver.
      double defect_inf = 0.0;
      const double pen = nonlinear_penalty(X_new, U_new, sigma_new, defect_inf);
      const double phi = objective(X_new, sigma_new);
      const double dL = J_ref - (phi + settings.w_virtual * nu1);
      const double dJ = J_ref - (phi + settings.w_virtual * pen);
      info.defect = defect_inf;
      info.predicted_decrease = dL;
      info.actual_decrease = dJ;
      // ΔL ≤ 0: the model sees no descent (only possible at a stationary reference or from
      // round-off); the step is not trusted.
      const double rho = dL > 0.0 ? dJ / dL : -std::numeric_limits<double>::infinity();
      info.rho = rho;
      // Stop on a small predicted decrease (SCpp's change_threshold) or a small step (the
      // Penalty criterion; SCPToolbox's ε_abs) — the first alone waits for w_virtual × the
      // remaining defect to fall below cost_tol.
      converged = rho_rule && nu1 < settings.nu_tol && std::isfinite(pen) &&
                  (dL < settings.cost_tol || trust < settings.delta_tol);
      info.accepted = !rho_rule || converged || (std::isfinite(dJ) && rho >= settings.rho0);
      if (!rho_rule) {
        rho_rule = nu1 < settings.nu_tol;
      } else if (!converged) {
        if (!info.accepted || rho < settings.rho1)
          radius = std::max(settings.tr_radius_min, radius / settings.tr_shrink);
        else if (rho >= settings.rho2)
          radius = std::min(settings.tr_radius_max, radius * settings.tr_grow);
      }
      if (info.accepted) {
        X_ref.swap(X_new);
        U_ref.swap(U_new);
        sigma_ref = sigma_new;
        discretised = false;
      } else {
        ++r.rejected_steps;
      }
    }
    const double t_def = seconds_since(t0);
    info.discretisation_time_s += t_def;
    r.discretisation_time_s += t_def;
    if (info.accepted) {
      r.nu_norm1 = nu1;
      r.trust_sum = trust;
      r.defect = info.defect;
    }
    r.history.push_back(info);
    if (callback) callback(info);
    if (converged) {
      r.status = Status::Converged;
      break;
    }
  }
  if (r.status == Status::Unsolved) r.status = Status::MaxIterations;
  for (int k = 0; k < K; ++k) r.X.col(k) = from_frame(settings.velocity_frame, X_ref.col(k));
  r.U = U_ref;
  r.sigma = sigma_ref;
  r.total_time_s = seconds_since(t_start);
  return r;
}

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
  d.result.history.reserve(static_cast<std::size_t>(settings.max_iterations));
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
    U.col(k) = d.model.hover_thrust(x);  // depends on mass and attitude only
  }
  sigma = p.t_f_guess;
}

}  // namespace hoclbf::scvx
