// Disturbances and sensing between the true plant and the control law
// (include/hoclbf/sim/uncertainty.hpp, docs/simulation.md §Uncertainty).
#include "hoclbf/sim/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hoclbf/math/format.hpp"
#include "hoclbf/math/quaternion.hpp"

namespace hoclbf::sim {

std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t a = seed;
  std::uint64_t b = stream ^ 0x6a09e667f3bcc909ULL;  // keeps (s, 0) apart from plain s
  const std::uint64_t hs = splitmix64(a);
  return hs ^ splitmix64(b) * 0xd1342543de82ef95ULL;
}

void NormalRng::seed_with(std::uint64_t seed) noexcept {
  std::uint64_t sm = seed;
  for (auto& w : s_) w = splitmix64(sm);
  has_spare_ = false;
  spare_ = 0.0;
}

std::uint64_t NormalRng::next_u64() noexcept {
  const auto rotl = [](std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
  const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double NormalRng::uniform() noexcept {
  // (k + 0.5)·2⁻⁵³ for a 53-bit k: in (0, 1), symmetric about 1/2.
  return (static_cast<double>(next_u64() >> 11) + 0.5) * 0x1.0p-53;
}

double NormalRng::normal() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u = 0.0, v = 0.0, s = 0.0;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

// ---- GaussMarkovDisturbance -------------------------------------------------------------

namespace {
[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}
using math::format_number;
}  // namespace

GaussMarkovDisturbance::GaussMarkovDisturbance(std::vector<Channel> channels, std::uint64_t seed,
                                               int window)
    : channels_(std::move(channels)), seed_(seed) {
  if (window < 4) bad("GaussMarkovDisturbance: window must be >= 4, got " + std::to_string(window));
  state_.resize(channels_.size());
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Channel& c = channels_[i];
    const std::string at = "GaussMarkovDisturbance: channel " + std::to_string(i) + " ";
    if (!std::isfinite(c.constant))
      bad(at + "constant must be finite, got " + format_number(c.constant));
    if (!(c.intensity >= 0.0) || !std::isfinite(c.intensity))
      bad(at + "intensity must be >= 0, got " + format_number(c.intensity));
    if (!(c.correlation_time > 0.0) || !std::isfinite(c.correlation_time))
      bad(at + "correlation_time must be > 0, got " + format_number(c.correlation_time));
    if (!(c.sample_time > 0.0) || !std::isfinite(c.sample_time))
      bad(at + "sample_time must be > 0, got " + format_number(c.sample_time));
    State& s = state_[i];
    s.rho = std::exp(-c.sample_time / c.correlation_time);
    s.innovation = c.intensity * std::sqrt(1.0 - s.rho * s.rho);
    if (c.intensity > 0.0) s.ring.assign(static_cast<std::size_t>(window), 0.0);
    restart(i);
  }
}

void GaussMarkovDisturbance::restart(std::size_t i) noexcept {
  State& s = state_[i];
  s.rng.seed_with(derive_seed(seed_, i));
  s.next = 0;
  s.last = 0.0;
}

void GaussMarkovDisturbance::reset() {
  for (std::size_t i = 0; i < state_.size(); ++i) restart(i);
}

void GaussMarkovDisturbance::generate_through(std::size_t i, long long k) noexcept {
  State& s = state_[i];
  const auto w = static_cast<long long>(s.ring.size());
  if (k < s.next - w) restart(i);  // behind the window: replay from the start
  const double sigma = channels_[i].intensity;
  while (s.next <= k) {
    const double g =
        s.next == 0 ? sigma * s.rng.normal() : s.rho * s.last + s.innovation * s.rng.normal();
    s.ring[static_cast<std::size_t>(s.next % w)] = g;
    s.last = g;
    ++s.next;
  }
}

double GaussMarkovDisturbance::sample(std::size_t channel, long long k) noexcept {
  const State& s = state_[channel];
  if (s.ring.empty()) return 0.0;
  if (k < 0) k = 0;
  generate_through(channel, k);
  return s.ring[static_cast<std::size_t>(k % static_cast<long long>(s.ring.size()))];
}

double GaussMarkovDisturbance::gust(std::size_t channel, double t) noexcept {
  const State& s = state_[channel];
  if (s.ring.empty() || !std::isfinite(t)) return 0.0;
  const double delta = channels_[channel].sample_time;
  // Capped so the grid index fits a long long (2⁵³ samples: beyond any run).
  const double pos = t > 0.0 ? std::min(t / delta, 0x1.0p53) : 0.0;
  const double fl = std::floor(pos);
  const auto k = static_cast<long long>(fl);
  const double frac = pos - fl;
  // k + 1 first: generating it keeps k in the window (window ≥ 4).
  const double g1 = sample(channel, k + 1);
  const double g0 = sample(channel, k);
  return g0 + frac * (g1 - g0);
}

void GaussMarkovDisturbance::evaluate(double t, const Eigen::VectorXd&,
                                      Eigen::VectorXd& d) noexcept {
  const auto n = std::min<Eigen::Index>(d.size(), static_cast<Eigen::Index>(channels_.size()));
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    d(i) = state_[ui].ring.empty() ? channels_[ui].constant : channels_[ui].constant + gust(ui, t);
  }
}

// ---- NoisySensing -----------------------------------------------------------------------

NoisySensing::NoisySensing(Settings settings, int state_dim, std::uint64_t seed)
    : s_(std::move(settings)), seed_(seed) {
  if (s_.delay_steps < 0 || s_.delay_steps > 1)
    bad("NoisySensing: delay_steps must be 0 or 1, got " + std::to_string(s_.delay_steps));
  for (Group& g : s_.groups) {
    const std::string at = "NoisySensing: group \"" + g.name + "\" ";
    if (g.offset < 0 || g.size < 1 || g.offset + g.size > state_dim)
      bad(at + "does not fit a state of " + std::to_string(state_dim) + " entries");
    if (g.quaternion && g.size != 4)
      bad(at + "is a quaternion group but has " + std::to_string(g.size) + " entries, not 4");
    const Eigen::Index len = g.quaternion ? 3 : g.size;
    if (g.noise.size() == 0) g.noise = Eigen::VectorXd::Zero(len);
    if (g.bias.size() == 0) g.bias = Eigen::VectorXd::Zero(len);
    if (g.noise.size() != len || g.bias.size() != len)
      bad(at + "needs " + std::to_string(len) + " noise and bias values, got " +
          std::to_string(g.noise.size()) + " and " + std::to_string(g.bias.size()));
    for (Eigen::Index i = 0; i < len; ++i) {
      if (!(g.noise(i) >= 0.0) || !std::isfinite(g.noise(i)))
        bad(at + "noise must be >= 0, got " + format_number(g.noise(i)));
      if (!std::isfinite(g.bias(i)))
        bad(at + "bias must be finite, got " + format_number(g.bias(i)));
    }
    rng_.emplace_back(derive_seed(seed_, static_cast<std::uint64_t>(g.offset)));
  }
  current_ = Eigen::VectorXd::Zero(state_dim);
  previous_ = Eigen::VectorXd::Zero(state_dim);
}

void NoisySensing::reset(const Eigen::VectorXd&) {
  for (std::size_t i = 0; i < s_.groups.size(); ++i)
    rng_[i].seed_with(derive_seed(seed_, static_cast<std::uint64_t>(s_.groups[i].offset)));
  have_previous_ = false;
}

void NoisySensing::estimate(const Eigen::VectorXd& x, Eigen::VectorXd& out) noexcept {
  out = x;
  for (std::size_t gi = 0; gi < s_.groups.size(); ++gi) {
    const Group& g = s_.groups[gi];
    NormalRng& rng = rng_[gi];
    const bool noisy = (g.noise.array() > 0.0).any();
    if (!noisy && (g.bias.array() == 0.0).all()) continue;
    if (g.quaternion) {
      Eigen::Vector3d theta = g.bias;
      if (noisy)
        for (int i = 0; i < 3; ++i) theta(i) += g.noise(i) * rng.normal();
      const double angle = theta.norm();
      Eigen::Vector4d dq(1.0, 0.0, 0.0, 0.0);
      if (angle > 0.0) {
        dq(0) = std::cos(0.5 * angle);
        dq.tail<3>() = (std::sin(0.5 * angle) / angle) * theta;
      }
      const Eigen::Vector4d q = x.segment<4>(g.offset);
      const Eigen::Vector4d qe = math::product(q, dq);
      out.segment<4>(g.offset) = qe / qe.norm();
    } else {
      for (int i = 0; i < g.size; ++i) {
        double e = g.bias(i);
        if (noisy) e += g.noise(i) * rng.normal();
        out(g.offset + i) += e;
      }
    }
  }
}

void NoisySensing::measure(double, const Eigen::VectorXd& x_true, Eigen::VectorXd& x_est) noexcept {
  if (s_.delay_steps == 0) {
    estimate(x_true, x_est);
    return;
  }
  estimate(x_true, current_);
  x_est = have_previous_ ? previous_ : current_;
  previous_ = current_;
  have_previous_ = true;
}

}  // namespace hoclbf::sim
