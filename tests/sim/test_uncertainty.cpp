// Gusts and sensing noise (include/hoclbf/sim/uncertainty.hpp) against the analytic
// statistics of a first-order Gauss–Markov process and of Gaussian noise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "allocation_counter.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/uncertainty.hpp"
#include "test_systems.hpp"

namespace hoclbf::sim {
namespace {

using Channel = GaussMarkovDisturbance::Channel;

std::vector<double> grid_samples(GaussMarkovDisturbance& d, long long n) {
  std::vector<double> g(static_cast<std::size_t>(n));
  for (long long k = 0; k < n; ++k) g[static_cast<std::size_t>(k)] = d.sample(0, k);
  return g;
}

// AR(1) with ρ = e^{−Δ/τ}: the sample variance of N samples has a relative standard error
// √(2(1 + ρ²)/(N(1 − ρ²))); the tolerance is five of them.
TEST(GaussMarkov, StationaryVarianceIsTheIntensitySquared) {
  const double sigma = 0.3, tau = 2.0, delta = 1.0;
  GaussMarkovDisturbance d({{.intensity = sigma, .correlation_time = tau, .sample_time = delta}},
                           42);
  const long long n = 200000;
  const std::vector<double> g = grid_samples(d, n);
  double sum2 = 0.0;
  for (double v : g) sum2 += v * v;
  const double var = sum2 / static_cast<double>(n);
  const double rho = std::exp(-delta / tau);
  const double rel_se =
      std::sqrt(2.0 * (1.0 + rho * rho) / (static_cast<double>(n) * (1.0 - rho * rho)));
  EXPECT_NEAR(var / (sigma * sigma), 1.0, 5.0 * rel_se);
}

// The lag-1 sample autocorrelation of an AR(1) has standard error ≈ √((1 − ρ²)/N).
TEST(GaussMarkov, LagOneAutocorrelationIsExpOfMinusDeltaOverTau) {
  const double sigma = 1.0, tau = 0.5, delta = 0.2;
  GaussMarkovDisturbance d({{.intensity = sigma, .correlation_time = tau, .sample_time = delta}},
                           7);
  const long long n = 200000;
  const std::vector<double> g = grid_samples(d, n);
  double c0 = 0.0, c1 = 0.0;
  for (long long k = 0; k + 1 < n; ++k) {
    c0 += g[static_cast<std::size_t>(k)] * g[static_cast<std::size_t>(k)];
    c1 += g[static_cast<std::size_t>(k)] * g[static_cast<std::size_t>(k + 1)];
  }
  const double rho = std::exp(-delta / tau);
  const double se = std::sqrt((1.0 - rho * rho) / static_cast<double>(n));
  EXPECT_NEAR(c1 / c0, rho, 5.0 * se);
}

// Started from the stationary law: g_0 over many seeds has std-dev σ (se σ/√(2N) relative).
TEST(GaussMarkov, FirstSampleIsDrawnFromTheStationaryDistribution) {
  const double sigma = 0.2;
  const int n = 20000;
  double sum2 = 0.0;
  for (int s = 0; s < n; ++s) {
    GaussMarkovDisturbance d({{.intensity = sigma, .correlation_time = 1.0}},
                             static_cast<std::uint64_t>(s));
    sum2 += d.sample(0, 0) * d.sample(0, 0);
  }
  EXPECT_NEAR(std::sqrt(sum2 / n) / sigma, 1.0, 5.0 / std::sqrt(2.0 * n));
}

TEST(GaussMarkov, SameSeedGivesTheSameSequenceAndAnotherSeedAnother) {
  const std::vector<Channel> ch = {{.intensity = 1.0, .correlation_time = 1.0},
                                   {.intensity = 1.0, .correlation_time = 0.3}};
  GaussMarkovDisturbance a(ch, 123), b(ch, 123), c(ch, 124);
  int differ = 0;
  for (long long k = 0; k < 1000; ++k)
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(a.sample(i, k), b.sample(i, k));
      if (a.sample(i, k) != c.sample(i, k)) ++differ;
    }
  EXPECT_EQ(differ, 2000);
  // The two channels are distinct streams.
  EXPECT_NE(a.sample(0, 5), a.sample(1, 5));
}

TEST(GaussMarkov, EvaluateInterpolatesLinearlyBetweenGridSamples) {
  GaussMarkovDisturbance d(
      {{.constant = 0.5, .intensity = 1.0, .correlation_time = 1.0, .sample_time = 0.25}}, 9);
  Eigen::VectorXd out(1);
  const Eigen::VectorXd x;
  for (double t : {0.0, 0.1, 0.3, 1.7, 3.33}) {
    const double pos = t / 0.25;
    const auto k = static_cast<long long>(std::floor(pos));
    const double f = pos - static_cast<double>(k);
    const double expect = 0.5 + (1.0 - f) * d.sample(0, k) + f * d.sample(0, k + 1);
    d.evaluate(t, x, out);
    EXPECT_NEAR(out(0), expect, 1e-14) << "t = " << t;
  }
}

// The integrator evaluates within its control period in any order, repeats times and
// restarts rejected steps: every value must be the one of a forward pass.
TEST(GaussMarkov, EvaluateIsAFunctionOfTimeWhateverTheCallOrder) {
  const std::vector<Channel> ch = {
      {.intensity = 1.0, .correlation_time = 0.4, .sample_time = 0.01}};
  GaussMarkovDisturbance forward(ch, 5), shuffled(ch, 5);
  const Eigen::VectorXd x;
  Eigen::VectorXd d(1);
  std::vector<double> times;
  for (int i = 0; i <= 4000; ++i) times.push_back(0.00137 * i);
  std::vector<double> ref;
  for (double t : times) {
    forward.evaluate(t, x, d);
    ref.push_back(d(0));
  }
  // Periods of 40 calls, each period's calls in a random order (and the first one again).
  std::mt19937 gen(1);
  std::vector<std::size_t> idx(times.size());
  std::iota(idx.begin(), idx.end(), 0u);
  for (std::size_t p = 0; p < idx.size(); p += 40)
    std::shuffle(idx.begin() + static_cast<long>(p),
                 idx.begin() + static_cast<long>(std::min(p + 40, idx.size())), gen);
  for (std::size_t j : idx) {
    shuffled.evaluate(times[j], x, d);
    ASSERT_EQ(d(0), ref[j]) << "t = " << times[j];
  }
  // Far behind the window: regenerated from the start, the same value.
  shuffled.evaluate(times[10], x, d);
  EXPECT_EQ(d(0), ref[10]);
}

TEST(GaussMarkov, ResetRestartsTheSameSequence) {
  GaussMarkovDisturbance d({{.intensity = 1.0, .correlation_time = 1.0}}, 77);
  const std::vector<double> first = grid_samples(d, 50);
  d.reset();
  EXPECT_EQ(grid_samples(d, 50), first);
}

TEST(GaussMarkov, ZeroIntensityIsTheConstant) {
  GaussMarkovDisturbance d({{.constant = 0.02}, {.constant = -1.5}}, 3);
  Eigen::VectorXd out(2);
  d.evaluate(12.3, Eigen::VectorXd(), out);
  EXPECT_EQ(out(0), 0.02);
  EXPECT_EQ(out(1), -1.5);
}

TEST(GaussMarkov, RejectsNegativeIntensityAndNonPositiveTimes) {
  EXPECT_THROW(GaussMarkovDisturbance({{.intensity = -0.1}}, 0), std::invalid_argument);
  EXPECT_THROW(GaussMarkovDisturbance({{.intensity = 0.1, .correlation_time = 0.0}}, 0),
               std::invalid_argument);
  EXPECT_THROW(GaussMarkovDisturbance({{.intensity = 0.1, .sample_time = -1.0}}, 0),
               std::invalid_argument);
  EXPECT_THROW(GaussMarkovDisturbance({{.constant = std::nan("")}}, 0), std::invalid_argument);
}

TEST(GaussMarkov, EvaluateAllocatesNothing) {
  GaussMarkovDisturbance d(
      {{.intensity = 1.0, .correlation_time = 0.5, .sample_time = 0.01}, {.constant = 1.0}}, 1);
  Eigen::VectorXd out(2);
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  d.evaluate(0.0, x, out);
  hoclbf::testing::AllocationCounter counter;
  for (int i = 0; i < 10000; ++i) d.evaluate(0.003 * i, x, out);
  d.evaluate(0.5, x, out);  // behind the window: replay
  EXPECT_EQ(counter.count(), 0u);
}

TEST(Seeds, DerivedStreamsDiffer) {
  EXPECT_NE(derive_seed(0, kDisturbanceStream), derive_seed(0, kSensingStream));
  EXPECT_NE(derive_seed(0, 1), derive_seed(1, 1));
  EXPECT_NE(derive_seed(1, 0), 1u);
  EXPECT_EQ(derive_seed(5, 2), derive_seed(5, 2));
}

// ---- sensing -------------------------------------------------------------------------

NoisySensing::Settings two_groups(double sigma_a, double bias_b) {
  NoisySensing::Settings s;
  s.groups.push_back(
      {.name = "a", .offset = 0, .size = 2, .noise = Eigen::Vector2d(sigma_a, 2.0 * sigma_a)});
  s.groups.push_back(
      {.name = "b", .offset = 2, .size = 1, .bias = Eigen::VectorXd::Constant(1, bias_b)});
  return s;
}

TEST(NoisySensing, NoiseHasTheGroupsStandardDeviation) {
  NoisySensing sensor(two_groups(0.05, 0.0), 4, 11);
  const Eigen::Vector4d x(1.0, -2.0, 3.0, 4.0);
  Eigen::VectorXd est(4);
  const int n = 40000;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), sum2 = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    sensor.measure(0.01 * k, x, est);
    const Eigen::Vector2d e = est.head<2>() - x.head<2>();
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  const Eigen::Vector2d sd = (sum2 / n).cwiseSqrt();
  const double tol = 5.0 / std::sqrt(2.0 * n);  // relative se of a std-dev estimate
  EXPECT_NEAR(sd(0) / 0.05, 1.0, tol);
  EXPECT_NEAR(sd(1) / 0.10, 1.0, tol);
  EXPECT_NEAR(sum(0) / n, 0.0, 5.0 * 0.05 / std::sqrt(n));
}

TEST(NoisySensing, BiasIsAddedAndUnlistedGroupsPassExactly) {
  NoisySensing sensor(two_groups(0.0, 0.25), 4, 11);
  const Eigen::Vector4d x(1.0, -2.0, 3.0, 4.0);
  Eigen::VectorXd est(4);
  sensor.measure(0.0, x, est);
  EXPECT_EQ(est(0), 1.0);
  EXPECT_EQ(est(1), -2.0);
  EXPECT_EQ(est(2), 3.25);
  EXPECT_EQ(est(3), 4.0);
}

TEST(NoisySensing, OneStepDelayGivesThePreviousEstimate) {
  NoisySensing::Settings s;
  s.groups.push_back(
      {.name = "a", .offset = 0, .size = 1, .bias = Eigen::VectorXd::Constant(1, 0.5)});
  s.delay_steps = 1;
  NoisySensing sensor(s, 1, 0);
  Eigen::VectorXd est(1);
  sensor.reset(Eigen::VectorXd::Constant(1, 0.0));
  sensor.measure(0.0, Eigen::VectorXd::Constant(1, 10.0), est);
  EXPECT_EQ(est(0), 10.5);  // first step: the current estimate
  sensor.measure(0.1, Eigen::VectorXd::Constant(1, 20.0), est);
  EXPECT_EQ(est(0), 10.5);
  sensor.measure(0.2, Eigen::VectorXd::Constant(1, 30.0), est);
  EXPECT_EQ(est(0), 20.5);
  sensor.reset(Eigen::VectorXd::Constant(1, 0.0));
  sensor.measure(0.0, Eigen::VectorXd::Constant(1, 40.0), est);
  EXPECT_EQ(est(0), 40.5);
}

// A quaternion group is rotated by a body-frame rotation vector with std-dev σ per axis: the
// estimate stays a unit quaternion, and the error rotation 2·vec(q* ⊗ q̂) has std-dev σ.
TEST(NoisySensing, QuaternionNoiseIsASmallRotationAndStaysUnit) {
  const double sigma = 0.01;
  NoisySensing::Settings s;
  s.groups.push_back({.name = "q",
                      .offset = 1,
                      .size = 4,
                      .noise = Eigen::Vector3d::Constant(sigma),
                      .quaternion = true});
  NoisySensing sensor(s, 5, 3);
  Eigen::VectorXd x(5);
  const Eigen::Vector4d q = math::normalise(Eigen::Vector4d(0.9, 0.1, -0.3, 0.2));
  x << 7.0, q;
  Eigen::VectorXd est(5);
  const int n = 20000;
  Eigen::Vector3d sum2 = Eigen::Vector3d::Zero();
  double worst_norm = 0.0;
  for (int k = 0; k < n; ++k) {
    sensor.measure(0.0, x, est);
    const Eigen::Vector4d qe = est.segment<4>(1);
    worst_norm = std::max(worst_norm, std::abs(qe.norm() - 1.0));
    const Eigen::Vector4d err = math::product(math::conjugate(q), qe);
    const Eigen::Vector3d theta = 2.0 * err.tail<3>() * (err(0) < 0 ? -1.0 : 1.0);
    sum2 += theta.cwiseProduct(theta);
    ASSERT_EQ(est(0), 7.0);
  }
  EXPECT_LT(worst_norm, 1e-15);
  const double tol = 5.0 / std::sqrt(2.0 * n);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(sum2(i) / n) / sigma, 1.0, tol) << i;
}

TEST(NoisySensing, SameSeedSameNoiseAndResetRepeatsIt) {
  NoisySensing a(two_groups(0.1, 0.0), 4, 99), b(two_groups(0.1, 0.0), 4, 99),
      c(two_groups(0.1, 0.0), 4, 100);
  const Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Eigen::VectorXd ea(4), eb(4), ec(4);
  a.measure(0.0, x, ea);
  b.measure(0.0, x, eb);
  c.measure(0.0, x, ec);
  EXPECT_EQ(ea, eb);
  EXPECT_NE(ea, ec);
  a.reset(x);
  a.measure(0.0, x, eb);
  EXPECT_EQ(ea, eb);
}

TEST(NoisySensing, RejectsBadGroups) {
  NoisySensing::Settings s;
  s.groups.push_back({.name = "q", .offset = 0, .size = 3, .quaternion = true});
  EXPECT_THROW(NoisySensing(s, 4, 0), std::invalid_argument);
  s.groups = {{.name = "a", .offset = 2, .size = 3}};
  EXPECT_THROW(NoisySensing(s, 4, 0), std::invalid_argument);
  s.groups = {{.name = "a", .offset = 0, .size = 1, .noise = Eigen::VectorXd::Constant(1, -1.0)}};
  EXPECT_THROW(NoisySensing(s, 4, 0), std::invalid_argument);
  s.groups.clear();
  s.delay_steps = 2;
  EXPECT_THROW(NoisySensing(s, 4, 0), std::invalid_argument);
}

// In the loop: on ẋ = u with u = 1 the true state at t is x₀ + t; with delay_steps = 1 the
// law at t receives x₀ + max(t − dt, 0) (plus the bias).
class DelayCheckingLaw final : public testing::NamedLaw {
 public:
  DelayCheckingLaw(double x0, double dt) : NamedLaw({}, 1, 1), x0_(x0), dt_(dt) {}
  void control(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u,
               StepReport&) noexcept override {
    ++calls;
    if (std::abs(x(0) - (x0_ + std::max(t - dt_, 0.0) + 0.5)) > 1e-12) ++mismatches;
    u(0) = 1.0;
  }
  int calls = 0, mismatches = 0;

 private:
  double x0_, dt_;
};

TEST(NoisySensing, InTheLoopTheDelayedLawSeesThePreviousStepsState) {
  testing::IntegratorPlant plant;
  DelayCheckingLaw law(0.25, 0.1);
  NoisySensing::Settings s;
  s.groups.push_back(
      {.name = "x", .offset = 0, .size = 1, .bias = Eigen::VectorXd::Constant(1, 0.5)});
  s.delay_steps = 1;
  NoisySensing sensor(s, 1, 0);
  LoopSettings ls;
  ls.dt = 0.1;
  ls.t_max = 1.0;
  ClosedLoop loop;
  loop.setup({.plant = &plant, .law = &law, .sensing = &sensor}, ls,
             Eigen::VectorXd::Constant(1, 0.25));
  loop.run();
  EXPECT_EQ(law.calls, 10);
  EXPECT_EQ(law.mismatches, 0);
}

TEST(NoisySensing, MeasureAllocatesNothing) {
  NoisySensing::Settings s = two_groups(0.1, 0.2);
  s.groups.push_back({.name = "q",
                      .offset = 3,
                      .size = 4,
                      .noise = Eigen::Vector3d::Constant(0.01),
                      .quaternion = true});
  s.delay_steps = 1;
  NoisySensing sensor(s, 7, 1);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(7), est(7);
  x(3) = 1.0;
  sensor.measure(0.0, x, est);
  hoclbf::testing::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k) sensor.measure(0.01 * k, x, est);
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace hoclbf::sim
