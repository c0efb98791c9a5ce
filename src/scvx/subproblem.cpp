// The per-iteration SOCP of SCvx for free-final-time 6-DoF powered landing (docs/method.md
// §10, docs/scvx.md §3): its pattern, built once, and the values written every iteration.
//
// Decision vector of the per-iteration SOCP (n = 18K + 1 + 28(K − 1)):
//   [x_0 u_0 | x_1 u_1 | … | x_{K−1} u_{K−1} | σ | ν⁺_0 … ν⁺_{K−2} | ν⁻_0 … ν⁻_{K−2}]
// with u_k = (T_k, τ_roll,k) (models/rocket6dof.hpp)
// with ν = ν⁺ − ν⁻, ν± ≥ 0, so ‖ν‖₁ = Σ(ν⁺ + ν⁻) at the optimum.
// Objective ½zᵀPz + qᵀz:
//   w_trust Σ_k ‖[x_k − x̄_k; u_k − ū_k]‖² + w_trust_sigma (σ − σ̄)² + w_virtual Σ(ν⁺ + ν⁻)
//   + w_time σ  (minimum time)   or   − w_fuel m_{K−1}  (minimum fuel)
//   + w_roll_torque Σ_k (τ_roll,k/τ_max)².
// The squared per-node trust region ‖[Δx_k; Δu_k]‖² ≤ η_k with w_trust Σ η_k in the cost is
// written directly as the quadratic term (η_k = ‖·‖² at the optimum), which the conic solver
// handles natively: P is constant, only q moves with the reference.
// Rows (Az + s = b): zero cone = x_0 = x(0), imposed x_{K−1} entries, dynamics;
// nonnegative = m_k ≥ m_dry, linearised ‖T_k‖ ≥ T_min, |τ_roll,k| ≤ τ_max, σ bounds, ν± ≥ 0;
// SOCs per node = glide slope, ‖ω‖ ≤ ω_max, ‖T‖ ≤ T_max, gimbal, (tilt).
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "solver_impl.hpp"

namespace hoclbf::scvx {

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
    inv_scale.segment<3>(kNx + models::Rocket6DoF::kThrust).setConstant(1.0 / (M * L));
    // The roll torque by its limit (it is 10³ times smaller than the thrust; unscaled, the
    // trust region would not hold it at all).
    if (par.roll_torque_max > 0.0)
      inv_scale(kNx + models::Rocket6DoF::kRollTorque) = 1.0 / par.roll_torque_max;
  }
  inv_scale2 = inv_scale.cwiseAbs2();
  n = kNode * K + 1 + 2 * kNx * (K - 1);

  using Triplet = Eigen::Triplet<double, int>;
  std::vector<Triplet> trip;
  std::vector<double> b;
  trip.reserve(static_cast<std::size_t>(K) * 400);
  std::vector<conic::Cone> cones;
  int row = 0;
  using Row = detail::PathChecker::Row;
  for (auto& rows : row_path) rows.assign(static_cast<std::size_t>(K), -1);
  const auto mark = [&](Row which, int k, int r) {
    row_path[which][static_cast<std::size_t>(k)] = r;
  };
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
    // Free final yaw: of the quaternion only q₁ = q₂ = 0 (validate() checks x_final upright).
    if (problem.final_yaw_free &&
        (i == models::Rocket6DoF::kAttitude || i == models::Rocket6DoF::kAttitude + 3))
      continue;
    add(row, ix(K - 1) + i, 1.0);
    b.push_back(xf_f(i));
    ++row;
  }
  if (problem.final_lateral_thrust_zero)  // T_x = T_y = 0 at the last node (SCpp)
    for (int i = 0; i < 2; ++i) {
      add(row++, iu(K - 1) + models::Rocket6DoF::kThrust + i, 1.0);
      b.push_back(0.0);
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
    mark(Row::kThrustMin, k, row);
    for (int j = 0; j < 3; ++j) tid_tmin.push_back(add(row, iu(k) + j, 0.0));
    b.push_back(-par.T_min);
    ++row;
  }
  for (int k = 0; k < K; ++k) {  // −τ_max ≤ τ_roll,k ≤ τ_max
    add(row++, iu(k) + models::Rocket6DoF::kRollTorque, 1.0);
    b.push_back(par.roll_torque_max);
    add(row++, iu(k) + models::Rocket6DoF::kRollTorque, -1.0);
    b.push_back(par.roll_torque_max);
  }
  add(row++, isigma(), -1.0);  // σ ≥ σ_min
  b.push_back(-settings.sigma_min);
  add(row++, isigma(), 1.0);  // σ ≤ σ_max
  b.push_back(settings.sigma_max);
  adaptive = settings.trust_region != TrustRegion::Penalty;
  al = settings.trust_region == TrustRegion::AugmentedLagrangian;
  hard = settings.trust_region == TrustRegion::AdaptiveRadius || al;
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
  // The apex d = R_g cot γ below the landing site (docs/rocket.md §1): the controller's cone.
  const double apex_depth = models::glide_slope_apex_depth(par);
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
    // Glide slope ‖(r − r_f)_xy‖ ≤ tan γ ((r − r_f)_z + d) (method.md §8.2, the apex d below
    // the site). With d = 0 an imposed landing site puts the last node on the apex (s = 0, no
    // interior): it is left out there.
    if (glide && !(k == K - 1 && r_final_fixed && apex_depth == 0.0)) {
      mark(Row::kGlide, k, row);
      add(row, r0 + 2, -tan_gs);
      b.push_back(tan_gs * (apex_depth - r_f(2)));
      add(row + 1, r0 + 0, -1.0);
      b.push_back(-r_f(0));
      add(row + 2, r0 + 1, -1.0);
      b.push_back(-r_f(1));
      row += 3;
      cones.push_back({conic::ConeType::SecondOrder, 3});
    }
    // ‖ω‖ ≤ ω_max
    mark(Row::kRate, k, row);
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
      mark(Row::kTilt, k, row);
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
    // Per-node trust region ‖S⁻¹[x_k − x̄_k; u_k − ū_k]‖₂ ≤ r as SOC(19):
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

  // P: diagonal, constant; the penalised trust region (the adaptive one is a cone) and the
  // roll-torque effort.
  roll_weight = par.roll_torque_max > 0.0
                    ? settings.w_roll_torque / (par.roll_torque_max * par.roll_torque_max)
                    : 0.0;
  constexpr int kTau = kNx + models::Rocket6DoF::kRollTorque;
  std::vector<Triplet> ptrip;
  if (!hard) {
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < kNx + kNu; ++i)
        ptrip.emplace_back(ix(k) + i, ix(k) + i,
                           2.0 * settings.w_trust / radius * inv_scale2(i) +
                               (i == kTau ? 2.0 * roll_weight : 0.0));
    ptrip.emplace_back(isigma(), isigma(), 2.0 * settings.w_trust_sigma / radius);
  } else {
    if (roll_weight > 0.0)
      for (int k = 0; k < K; ++k) ptrip.emplace_back(ix(k) + kTau, ix(k) + kTau, 2.0 * roll_weight);
    if (al)  // (w/2)‖S⁻¹ν‖² on ν⁺ and ν⁻ separately: at the optimum one of them is 0
      for (int k = 0; k + 1 < K; ++k)
        for (int i = 0; i < kNx; ++i) {
          ptrip.emplace_back(inup(k) + i, inup(k) + i, settings.al_w0 * inv_scale2(i));
          ptrip.emplace_back(inum(k) + i, inum(k) + i, settings.al_w0 * inv_scale2(i));
        }
  }
  socp.P.resize(n, n);
  socp.P.setFromTriplets(ptrip.begin(), ptrip.end());
  socp.P.makeCompressed();
  P_values.assign(socp.P.valuePtr(), socp.P.valuePtr() + socp.P.nonZeros());
  al_w = settings.al_w0;
  if (al) {
    // P is diagonal: the value of column c sits at outerIndexPtr[c].
    pos_P_nu.clear();
    for (int k = 0; k + 1 < K; ++k)
      for (int i = 0; i < kNx; ++i) {
        pos_P_nu.push_back(socp.P.outerIndexPtr()[inup(k) + i]);
        pos_P_nu.push_back(socp.P.outerIndexPtr()[inum(k) + i]);
      }
    lambda = Eigen::MatrixXd::Zero(kNx, K - 1);
    g_ref = Eigen::MatrixXd::Zero(kNx, K - 1);
    g_new = Eigen::MatrixXd::Zero(kNx, K - 1);
  }

  q_base = Eigen::VectorXd::Zero(n);
  if (settings.objective == Objective::MinimumTime)
    q_base(isigma()) = settings.w_time;
  else
    q_base(ix(K - 1) + models::Rocket6DoF::kMass) = -settings.w_fuel;
  if (!al)  // SCvx*: the ν prices follow λ (write_augmented_lagrangian)
    for (int k = 0; k + 1 < K; ++k)
      for (int i = 0; i < kNx; ++i) {
        q_base(inup(k) + i) = settings.w_virtual * inv_scale(i);
        q_base(inum(k) + i) = settings.w_virtual * inv_scale(i);
      }
  socp.q = q_base;

  A_values.assign(socp.A.valuePtr(), socp.A.valuePtr() + socp.A.nonZeros());
  b_values.assign(socp.b.data(), socp.b.data() + m);
  b_base = b_values;
  // cos θ = 1 − 2‖(q₁, q₂)‖² for a unit q: at the bound B, d‖(q₁, q₂)‖ = −d cos θ / (4B).
  tilt_unit = tilt ? 1.0 / (4.0 * tilt_bound) : 1.0;
  flow_corr = Eigen::MatrixXd::Zero(kNx, K - 1);
  tighten = Eigen::MatrixXd::Zero(Row::kMass, K);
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
      b_values[static_cast<std::size_t>(row_dyn + k * kNx + i)] = D.z(k)(i) + flow_corr(i, k);
    }
  }
  // Linearised minimum thrust about ū_k (Szmuk & Açıkmeşe 2018): ûᵀu_k ≥ T_min.
  for (int k = 0; k < K; ++k) {
    Eigen::Vector3d u_hat = U_ref.col(k).segment<3>(models::Rocket6DoF::kThrust);
    const double norm = u_hat.norm();
    u_hat = norm > 1e-9 ? Eigen::Vector3d(u_hat / norm) : Eigen::Vector3d::UnitZ();
    for (int j = 0; j < 3; ++j)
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
        P_values[static_cast<std::size_t>(kNode * k + i)] =
            2.0 * w * inv_scale2(i) +
            (i == kNx + models::Rocket6DoF::kRollTorque ? 2.0 * roll_weight : 0.0);
    P_values[static_cast<std::size_t>(kNode * K)] = 2.0 * ws;
    return;
  }
  if (al) write_augmented_lagrangian();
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

// SCvx*: λᵀS⁻¹ν + (w/2)‖S⁻¹ν‖² with ν = ν⁺ − ν⁻ (q and the ν± diagonal of P).
void Solver::Impl::write_augmented_lagrangian() {
  std::size_t p = 0;
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < kNx; ++i) {
      const double price = lambda(i, k) * inv_scale(i);
      q_values[static_cast<std::size_t>(inup(k) + i)] = price;
      q_values[static_cast<std::size_t>(inum(k) + i)] = -price;
      P_values[static_cast<std::size_t>(pos_P_nu[p++])] = al_w * inv_scale2(i);
      P_values[static_cast<std::size_t>(pos_P_nu[p++])] = al_w * inv_scale2(i);
    }
}

}  // namespace hoclbf::scvx

namespace hoclbf::scvx {

// The first entry of each tightened cone or row: bound − tightening (every path bound is
// written s = bound − (…) ≥ 0 in its first slack entry).
void Solver::Impl::write_path_bounds() {
  for (int c = 0; c < detail::PathChecker::kMass; ++c)
    for (int k = 0; k < K; ++k) {
      const int row = row_path[c][static_cast<std::size_t>(k)];
      if (row < 0) continue;
      const auto at = static_cast<std::size_t>(row);
      b_values[at] = b_base[at] - tighten(c, k);
    }
}

}  // namespace hoclbf::scvx
