// hoclbf::sim — what stands between the true plant and the control law: external
// disturbances acting on the plant and the sensing step that turns the true state into the
// law's state estimate (docs/simulation.md §Uncertainty). Both are optional parts of a closed
// loop; without them the law sees the true state and the plant feels no disturbance.
//
// Usage:
//   hoclbf::sim::ConstantDisturbance wind(Eigen::Vector3d(0.05, 0.0, 0.0));
//   loop.setup({.plant = &plant, .law = &law, .disturbance = &wind}, settings, x0);
//
//   // a steady wind plus a gust on the first channel, seeded from the run's seed:
//   hoclbf::sim::GaussMarkovDisturbance gusts(
//       {{.constant = 0.02, .intensity = 0.01, .correlation_time = 1.0, .sample_time = 0.1}},
//       hoclbf::sim::derive_seed(seed, hoclbf::sim::kDisturbanceStream));
//   // noise on two state groups, the law sees the previous step's estimate:
//   hoclbf::sim::NoisySensing sensor({.groups = {{.name = "r", .offset = 1, .size = 3,
//                                                 .noise = Eigen::Vector3d::Constant(0.01)}},
//                                     .delay_steps = 1},
//                                    14, hoclbf::sim::derive_seed(seed, kSensingStream));
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace hoclbf::sim {

/// d(t, x) for the plant's disturbance channels; evaluated at every right-hand-side call of
/// the integrator (so it may vary inside a control period). Allocation-free.
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  /// d presized to the plant's layout().disturbance.
  virtual void evaluate(double t, const Eigen::VectorXd& x, Eigen::VectorXd& d) noexcept = 0;
  /// Called once before a run.
  virtual void reset() {}
};

/// The same d at every time and state (a steady wind, a constant torque).
class ConstantDisturbance final : public Disturbance {
 public:
  explicit ConstantDisturbance(Eigen::VectorXd d) : d_(std::move(d)) {}
  void evaluate(double, const Eigen::VectorXd&, Eigen::VectorXd& d) noexcept override { d = d_; }
  const Eigen::VectorXd& value() const noexcept { return d_; }

 private:
  Eigen::VectorXd d_;
};

/// The state estimate the law receives at a control step from the true state.
class Sensing {
 public:
  virtual ~Sensing() = default;
  /// x_est presized to the state dimension. Allocation-free.
  virtual void measure(double t, const Eigen::VectorXd& x_true,
                       Eigen::VectorXd& x_est) noexcept = 0;
  /// Called once before a run with the initial true state.
  virtual void reset(const Eigen::VectorXd& /*x0*/) {}
};

// ---- Random numbers -------------------------------------------------------------------

/// Stream numbers for derive_seed(): each random part of a run draws from its own stream of
/// the run's seed, so adding sensing noise does not change the gusts and vice versa.
inline constexpr std::uint64_t kDisturbanceStream = 1;
inline constexpr std::uint64_t kSensingStream = 2;

/// One step of splitmix64 (Steele, Lea & Flood 2014) on `state`: the seed expander.
std::uint64_t splitmix64(std::uint64_t& state) noexcept;
/// The seed of sub-stream `stream` of `seed` (splitmix64 of both): distinct streams for
/// distinct (seed, stream) pairs, as far as a 64-bit hash can tell.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) noexcept;

/// xoshiro256++ (Blackman & Vigna) seeded by splitmix64, with standard normal deviates by
/// the Marsaglia polar method. Written out (not <random>'s distributions, whose output
/// differs between standard libraries) so a seed gives the same numbers everywhere.
class NormalRng {
 public:
  explicit NormalRng(std::uint64_t seed = 0) noexcept { seed_with(seed); }
  void seed_with(std::uint64_t seed) noexcept;
  std::uint64_t next_u64() noexcept;
  /// Uniform in (0, 1): 53 random bits, never 0.
  double uniform() noexcept;
  /// Standard normal N(0, 1).
  double normal() noexcept;

 private:
  std::uint64_t s_[4] = {};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// ---- Gusts: constant + first-order Gauss–Markov per channel ---------------------------

/// d_i(t) = constant_i + g_i(t) on every channel i, where g_i is a first-order Gauss–Markov
/// process (coloured noise, the one-pole form of a Dryden gust) with stationary standard
/// deviation σ (intensity) and correlation time τ: E[g(t) g(t+s)] = σ² e^{−|s|/τ}.
///
/// It is sampled exactly on the grid t_k = k·Δ (sample_time):
///   g_0 = σ w_0,   g_{k+1} = ρ g_k + σ √(1 − ρ²) w_{k+1},   ρ = e^{−Δ/τ},   w ~ N(0, 1),
/// (started from the stationary distribution) and linearly interpolated in between, so
/// evaluate(t) is a deterministic function of t and the seed: an integrator that evaluates
/// the same t twice, rejects a step or goes back within its control period gets the same
/// value. Times t < 0 give g(0). Samples are generated forward on demand into a small ring
/// window per channel (nothing is sized by the run's length); a call more than
/// `window − 2` samples behind the newest one regenerates the channel from its start (same
/// values, only slower). Each channel draws from its own stream derive_seed(seed, i).
class GaussMarkovDisturbance final : public Disturbance {
 public:
  struct Channel {
    double constant = 0.0;          ///< steady part (a steady wind)
    double intensity = 0.0;         ///< σ ≥ 0, stationary std-dev of the gust; 0 = none
    double correlation_time = 1.0;  ///< τ > 0
    double sample_time = 0.1;       ///< Δ > 0, the sample grid
  };
  /// Validates (std::invalid_argument naming the channel and field) and allocates the
  /// windows. window ≥ 4 samples per channel.
  GaussMarkovDisturbance(std::vector<Channel> channels, std::uint64_t seed, int window = 256);

  void evaluate(double t, const Eigen::VectorXd& x, Eigen::VectorXd& d) noexcept override;
  /// Restarts every channel's sequence (the same one).
  void reset() override;
  /// The gust part g_i(t) alone (no constant).
  double gust(std::size_t channel, double t) noexcept;
  /// The k-th grid sample g_i(k·Δ) (k ≥ 0).
  double sample(std::size_t channel, long long k) noexcept;

  const std::vector<Channel>& channels() const noexcept { return channels_; }
  std::uint64_t seed() const noexcept { return seed_; }

 private:
  struct State {
    double rho = 0.0, innovation = 0.0;  // ρ and σ√(1 − ρ²)
    NormalRng rng;
    std::vector<double> ring;  // samples [next − ring.size(), next), index k at k % size
    long long next = 0;        // index of the next sample to generate
    double last = 0.0;         // g_{next−1}
  };
  void restart(std::size_t i) noexcept;
  void generate_through(std::size_t i, long long k) noexcept;

  std::vector<Channel> channels_;
  std::vector<State> state_;
  std::uint64_t seed_ = 0;
};

// ---- Sensing: noise, bias and a one-step delay per state group ------------------------

/// The estimate the law receives: every listed state group perturbed by a constant bias and
/// Gaussian white noise (independent at each control step), optionally one control step
/// late. Unlisted groups are passed through exactly.
///   - an ordinary group:  x̂ = x + bias + σ ∘ w, entry by entry (noise, bias: `size` values);
///   - a quaternion group (4 entries, scalar-first unit quaternion, body → inertial):
///     x̂ = normalise(q ⊗ exp(½ (bias + σ ∘ w))), a small rotation about a body-frame
///     rotation vector (noise, bias: 3 values in rad), so the estimate stays a unit
///     quaternion. A group with zero noise and zero bias is passed through unchanged.
///   - delay_steps = 1: the law at control step k receives the estimate made at step k − 1
///     (at the first step, the current one).
/// Each group draws from its own stream derive_seed(seed, offset), so changing one group's
/// noise leaves the others' realisations alone.
class NoisySensing final : public Sensing {
 public:
  struct Group {
    std::string name;
    int offset = 0;
    int size = 1;
    Eigen::VectorXd noise{};  ///< σ ≥ 0 per entry (3 for a quaternion group); empty = 0
    Eigen::VectorXd bias{};   ///< per entry (3 for a quaternion group, rad); empty = 0
    bool quaternion = false;
  };
  struct Settings {
    std::vector<Group> groups;
    int delay_steps = 0;  ///< 0 or 1
  };
  /// Validates against the state dimension (std::invalid_argument naming the group).
  NoisySensing(Settings settings, int state_dim, std::uint64_t seed);

  void measure(double t, const Eigen::VectorXd& x_true, Eigen::VectorXd& x_est) noexcept override;
  /// Restarts every noise stream and forgets the delayed estimate.
  void reset(const Eigen::VectorXd& x0) override;

  const Settings& settings() const noexcept { return s_; }

 private:
  void estimate(const Eigen::VectorXd& x, Eigen::VectorXd& out) noexcept;
  Settings s_;
  std::uint64_t seed_ = 0;
  std::vector<NormalRng> rng_;
  Eigen::VectorXd current_, previous_;
  bool have_previous_ = false;
};

}  // namespace hoclbf::sim
