#include "control_step_problem.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace hoclbf::gen {

namespace {
// splitmix64: tiny, portable, reproducible.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  // Magnitude in [lo, hi] with a random sign, never zero (patterns must stay fixed).
  double signed_mag(double lo, double hi) { return (next() & 1 ? 1.0 : -1.0) * uniform(lo, hi); }
};

enum Var { T0 = 0, TAU = 3, DELTA = 4, C = 8, PP = 12, NVAR = 15 };
}  // namespace

ControlStepInstance control_step_problem(std::uint64_t seed) {
  Rng rng{seed * 0x2545F4914F6CDD1Dull + 1};
  const double t_min = 0.3, t_max = 5.0;
  const double cos_gimbal = std::cos(20.0 * std::numbers::pi / 180.0);
  const double c_lo = 0.1, c_hi = rng.uniform(2.0, 10.0);
  const double p_lo = 0.1, p_hi = rng.uniform(2.0, 20.0);

  // Strictly feasible point: thrust inside both cones and within limits.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(NVAR);
  const double tz = rng.uniform(0.6, 3.5);
  const double lateral = rng.uniform(0.0, 0.9) * tz * std::tan(20.0 * std::numbers::pi / 180.0);
  const double phi = rng.uniform(0.0, 2.0 * std::numbers::pi);
  x0[T0 + 0] = lateral * std::cos(phi);
  x0[T0 + 1] = lateral * std::sin(phi);
  x0[T0 + 2] = tz;
  const double tnorm = std::sqrt(tz * tz + lateral * lateral);
  x0[TAU] = tnorm + rng.uniform(0.05, 0.5) * (t_max - tnorm);
  for (int i = 0; i < 4; ++i) x0[DELTA + i] = rng.uniform(-0.5, 2.0);
  for (int i = 0; i < 4; ++i) x0[C + i] = rng.uniform(c_lo + 0.05, c_hi - 0.05);
  for (int i = 0; i < 3; ++i) x0[PP + i] = rng.uniform(p_lo + 0.05, p_hi - 0.05);

  std::vector<Eigen::Triplet<double>> trip;
  std::vector<double> slack;  // s at x0 for linear rows (strictly positive)
  int row = 0;
  // CLF rows: a_iᵀT + V_i c_i − δ_i ≤ b_i   (§8.1: V̇/V̈ affine in T, rate c_i times V_i).
  for (int i = 0; i < 4; ++i, ++row) {
    for (int k = 0; k < 3; ++k) trip.emplace_back(row, T0 + k, rng.signed_mag(0.05, 3.0));
    trip.emplace_back(row, DELTA + i, -1.0);
    trip.emplace_back(row, C + i, rng.uniform(0.01, 5.0));
    slack.push_back(rng.uniform(0.01, 2.0));
  }
  // CBF rows: −(g_jᵀT − α_j τ + h_j p_j) ≤ b_j   (§8.2: ψ ≥ 0 with class-K coefficient p_j).
  for (int j = 0; j < 3; ++j, ++row) {
    for (int k = 0; k < 3; ++k) trip.emplace_back(row, T0 + k, rng.signed_mag(0.05, 2.0));
    trip.emplace_back(row, TAU, rng.uniform(0.001, 0.05));
    trip.emplace_back(row, PP + j, -rng.uniform(0.01, 5.0));
    slack.push_back(rng.uniform(0.01, 2.0));
  }
  // Boxes: c ≤ c_hi, −c ≤ −c_lo, p ≤ p_hi, −p ≤ −p_lo.
  for (int i = 0; i < 4; ++i) {
    trip.emplace_back(row++, C + i, 1.0);
    trip.emplace_back(row++, C + i, -1.0);
  }
  for (int i = 0; i < 3; ++i) {
    trip.emplace_back(row++, PP + i, 1.0);
    trip.emplace_back(row++, PP + i, -1.0);
  }
  trip.emplace_back(row++, T0 + 2, -1.0);  // −T_z ≤ −T_min
  trip.emplace_back(row++, TAU, 1.0);      // τ ≤ T_max
  const int linear_rows = row;
  // SOC 1: s = (τ, T) = b − A x with b = 0.
  trip.emplace_back(row++, TAU, -1.0);
  for (int k = 0; k < 3; ++k) trip.emplace_back(row++, T0 + k, -1.0);
  // SOC 2: s = (T_z, cos20° T).
  trip.emplace_back(row++, T0 + 2, -1.0);
  for (int k = 0; k < 3; ++k) trip.emplace_back(row++, T0 + k, -cos_gimbal);

  ControlStepInstance inst;
  conic::Problem& p = inst.problem;
  p.A.resize(row, NVAR);
  p.A.setFromTriplets(trip.begin(), trip.end());
  p.A.makeCompressed();

  // b: linear rows from x0 plus slack (boxes and limits use their own constants, which x0
  // satisfies strictly by construction); cone rows b = 0.
  Eigen::VectorXd ax = p.A * x0;
  p.b = Eigen::VectorXd::Zero(row);
  for (int i = 0; i < 7; ++i) p.b[i] = ax[i] + slack[i];
  int r = 7;
  for (int i = 0; i < 4; ++i) {
    p.b[r++] = c_hi;
    p.b[r++] = -c_lo;
  }
  for (int i = 0; i < 3; ++i) {
    p.b[r++] = p_hi;
    p.b[r++] = -p_lo;
  }
  p.b[r++] = -t_min;
  p.b[r++] = t_max;
  (void)linear_rows;

  // Objective TᵀT + δᵀQδ − Σc − Σp as ½xᵀPx + qᵀx, Q diagonal positive.
  std::vector<Eigen::Triplet<double>> ptrip;
  for (int k = 0; k < 3; ++k) ptrip.emplace_back(T0 + k, T0 + k, 2.0);
  for (int i = 0; i < 4; ++i) ptrip.emplace_back(DELTA + i, DELTA + i, 2.0 * rng.uniform(1.0, 1e3));
  p.P.resize(NVAR, NVAR);
  p.P.setFromTriplets(ptrip.begin(), ptrip.end());
  p.P.makeCompressed();
  p.q = Eigen::VectorXd::Zero(NVAR);
  for (int i = 0; i < 4; ++i) p.q[C + i] = -1.0;
  for (int i = 0; i < 3; ++i) p.q[PP + i] = -1.0;
  p.cones = {{conic::ConeType::Nonnegative, linear_rows},
             {conic::ConeType::SecondOrder, 4},
             {conic::ConeType::SecondOrder, 4}};
  inst.feasible_point = x0;
  return inst;
}

}  // namespace hoclbf::gen
