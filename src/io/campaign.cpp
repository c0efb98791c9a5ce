// Monte Carlo campaigns (docs/campaigns.md): the campaign grammar, the per-run samples, one
// run's row, the threaded runner and the output files.
#include "hoclbf/io/campaign.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "hoclbf/io/atomic_file.hpp"
#include "hoclbf/io/campaign_scvx.hpp"
#include "hoclbf/io/input_file.hpp"
#include "hoclbf/io/run_output.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"
#include "hoclbf/math/format.hpp"
#include "hoclbf/math/quaternion.hpp"
#include "hoclbf/sim/closed_loop.hpp"
#include "hoclbf/sim/input_sequence.hpp"
#include "hoclbf/sim/uncertainty.hpp"

namespace hoclbf::io {

namespace {

using math::format_number;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;

// ---- random numbers: the sim layer's generator (sim::NormalRng, sim::derive_seed), whose
// own distributions give a sample that is the same with every standard library.

// FNV-1a of a key's text: the stream number of that key's draws within a run's seed.
std::uint64_t key_stream(const std::string& key) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char ch : key) h = (h ^ ch) * 0x100000001b3ULL;
  return h;
}

using Rng = sim::NormalRng;

// Probability mass of [a, b] under N(mean, std).
double normal_mass(double mean, double std, double a, double b) {
  const auto cdf = [&](double x) { return 0.5 * std::erfc(-(x - mean) / (std * std::sqrt(2.0))); };
  return cdf(b) - cdf(a);
}
// Truncated normal by rejection; parse_distribution guarantees a mass of at least kMinMass, so
// kMaxTries failing is a probability below 1e-40.
constexpr double kMinMass = 1e-3;
constexpr int kMaxTries = 100000;

std::string line_prefix(const std::string& file, int line) {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

int node_line(const toml::node& n) {
  return static_cast<int>(n.source().begin.line);
}

std::string type_name(const toml::node& n) {
  if (n.is_string()) return "string";
  if (n.is_integer()) return "integer";
  if (n.is_floating_point()) return "float";
  if (n.is_boolean()) return "boolean";
  if (n.is_array()) return "array";
  if (n.is_table()) return "table";
  return "date/time";
}

// Errors of one table of the campaign file: "FILE:LINE: KEY: message".
struct Where {
  std::string file;
  std::string key;  // "initial.r[2]", "campaign.runs", "initial.q.angle_deg"
  int line = 0;
  [[noreturn]] void fail(const std::string& message) const {
    throw CampaignError(line_prefix(file, line) + ": " + key + ": " + message);
  }
};

[[noreturn]] void throw_campaign_error(const std::string& message) {
  throw CampaignError(message);
}

// A table of the campaign file, read strictly (unknown keys are errors) by io::TableReader;
// its errors are CampaignErrors "FILE:LINE: KEY: message".
TableReader reader(const toml::table* t, const std::string& key, const std::string& file) {
  return TableReader(t, key, file, &throw_campaign_error);
}

// The location of one key of a table, for the helpers that report through a Where.
Where at(const TableReader& r, std::string_view key) {
  return {r.file(), r.key_path(key), r.line(key)};
}

// A required distribution table.
TableReader dist_table(TableReader& r, std::string_view key) {
  TableReader t = r.table(key);
  if (!t.present()) r.fail(key, "is required (a distribution table)");
  return t;
}

Distribution parse_distribution(TableReader r) {
  Distribution d;
  const std::string kind = r.string("dist");
  const auto bounds = [&] {
    d.min = r.number("min");
    d.max = r.number("max");
    if (!(d.min < d.max))
      r.fail("max", "must be > min (" + format_number(d.min) + "), got " + format_number(d.max));
  };
  const auto moments = [&] {
    d.mean = r.number("mean");
    d.std = r.number("std");
    if (!(d.std > 0.0)) r.fail("std", "must be > 0, got " + format_number(d.std));
  };
  if (kind == "uniform") {
    d.kind = Distribution::Kind::Uniform;
    bounds();
  } else if (kind == "normal") {
    d.kind = Distribution::Kind::Normal;
    moments();
  } else if (kind == "truncated_normal") {
    d.kind = Distribution::Kind::TruncatedNormal;
    moments();
    bounds();
    const double mass = normal_mass(d.mean, d.std, d.min, d.max);
    if (!(mass >= kMinMass))
      r.fail("min", "[min, max] = [" + format_number(d.min) + ", " + format_number(d.max) +
                        "] holds only " + format_number(mass) + " of N(" + format_number(d.mean) +
                        ", " + format_number(d.std) + "); at least " + format_number(kMinMass) +
                        " is needed");
  } else if (kind == "choice") {
    d.kind = Distribution::Kind::Choice;
    const toml::node* vn = r.value("values");
    if (vn == nullptr) r.fail("values", "is required (an array of numbers or of strings)");
    const toml::array* arr = vn->as_array();
    if (arr == nullptr || arr->empty())
      r.fail("values", "must be a non-empty array of numbers or of strings");
    d.integers = true;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const toml::node& e = *arr->get(i);
      if (e.is_string() && d.numbers.empty()) {
        d.strings.push_back(e.as_string()->get());
      } else if ((e.is_integer() || e.is_floating_point()) && d.strings.empty()) {
        const double v = e.is_integer() ? static_cast<double>(e.as_integer()->get())
                                        : e.as_floating_point()->get();
        if (!std::isfinite(v)) r.fail_entry("values", i, "must be finite, got " + format_number(v));
        d.integers = d.integers && e.is_integer();
        d.numbers.push_back(v);
      } else {
        r.fail_entry("values", i,
                     "is a " + type_name(e) + ": values must be all numbers or all strings");
      }
    }
    const std::size_t count = std::max(d.numbers.size(), d.strings.size());
    std::vector<double> weights(count, 1.0);
    if (const toml::node* wn = r.value("weights")) {
      const toml::array* wa = wn->as_array();
      if (wa == nullptr || wa->size() != count)
        r.fail("weights",
               "must be an array of " + std::to_string(count) + " numbers (one per value)");
      for (std::size_t i = 0; i < count; ++i) {
        const toml::node& e = *wa->get(i);
        const double v = e.is_integer()          ? static_cast<double>(e.as_integer()->get())
                         : e.is_floating_point() ? e.as_floating_point()->get()
                                                 : kNaN;
        if (!(v >= 0.0) || !std::isfinite(v))
          r.fail_entry("weights", i, "must be a finite number >= 0");
        weights[i] = v;
      }
    }
    double total = 0.0;
    for (double v : weights) total += v;
    if (!(total > 0.0)) r.fail("weights", "must not all be 0");
    double acc = 0.0;
    for (double v : weights) d.cumulative.push_back((acc += v) / total);
    d.cumulative.back() = 1.0;
  } else {
    r.fail("dist", "is not a known distribution: \"" + kind +
                       "\" (known: \"uniform\", \"normal\", \"truncated_normal\", \"choice\")");
  }
  r.finish();
  return d;
}

// One draw; a string choice returns its index in `choice_index`.
double draw(const Distribution& d, Rng& rng, int* choice_index = nullptr) {
  switch (d.kind) {
    case Distribution::Kind::Uniform:
      return d.min + (d.max - d.min) * rng.uniform();
    case Distribution::Kind::Normal:
      return d.mean + d.std * rng.normal();
    case Distribution::Kind::TruncatedNormal:
      for (int k = 0; k < kMaxTries; ++k) {
        const double v = d.mean + d.std * rng.normal();
        if (v >= d.min && v <= d.max) return v;
      }
      return std::clamp(d.mean, d.min, d.max);
    case Distribution::Kind::Choice: {
      const double u = rng.uniform();
      int i = 0;
      while (i + 1 < static_cast<int>(d.cumulative.size()) &&
             !(u < d.cumulative[static_cast<std::size_t>(i)]))
        ++i;
      if (choice_index != nullptr) *choice_index = i;
      return d.numbers.empty() ? 0.0 : d.numbers[static_cast<std::size_t>(i)];
    }
  }
  return kNaN;
}

KeyPath parse_key(const std::string& text, const Where& w) {
  KeyPath k;
  k.text = text;
  std::string body = text;
  if (!body.empty() && body.back() == ']') {
    const auto open = body.rfind('[');
    if (open == std::string::npos) w.fail("is not a key path (e.g. \"initial.r[2]\")");
    const std::string idx = body.substr(open + 1, body.size() - open - 2);
    if (idx.empty() ||
        !std::all_of(idx.begin(), idx.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        idx.size() > 6)
      w.fail("has a bad index \"[" + idx + "]\" (a non-negative integer)");
    k.index = std::stoi(idx);
    body = body.substr(0, open);
  }
  std::size_t start = 0;
  while (true) {
    const auto dot = body.find('.', start);
    const std::string seg = body.substr(start, dot == std::string::npos ? dot : dot - start);
    if (seg.empty()) w.fail("is not a key path: empty part (e.g. \"initial.r[2]\")");
    k.segments.push_back(seg);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (k.segments.size() < 2)
    w.fail("must name a key inside a table of the scenario (e.g. \"model.glide_slope_deg\")");
  return k;
}

// The node at a key path (the whole key, ignoring the index), or null. Throws through `w`
// when a part of the path is not a table.
const toml::node* find_node(const toml::table& root, const KeyPath& k, const Where* w) {
  const toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < k.segments.size(); ++i) {
    const toml::node* n = t->get(k.segments[i]);
    if (n == nullptr) return nullptr;
    if (!n->is_table()) {
      if (w != nullptr) w->fail("\"" + k.segments[i] + "\" is not a table in the base scenario");
      return nullptr;
    }
    t = n->as_table();
  }
  return t->get(k.segments.back());
}

toml::table& parent_table(toml::table& root, const KeyPath& k) {
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < k.segments.size(); ++i) {
    toml::node* n = t->get(k.segments[i]);
    if (n == nullptr) n = &t->insert_or_assign(k.segments[i], toml::table{}).first->second;
    t = n->as_table();  // find_node checked at load that existing parts are tables
  }
  return *t;
}

// A number of the sampled scenario (cone half-angle, attitude); nullopt if absent or no number.
std::optional<double> number_at(const toml::table& root, const KeyPath& k, int index) {
  const toml::node* n = find_node(root, k, nullptr);
  if (n == nullptr) return std::nullopt;
  if (index >= 0) {
    const toml::array* a = n->as_array();
    if (a == nullptr || static_cast<std::size_t>(index) >= a->size()) return std::nullopt;
    n = a->get(static_cast<std::size_t>(index));
  }
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n->as_floating_point()) return f->get();
  return std::nullopt;
}

void set_array(toml::table& root, const KeyPath& k, const double* v, int n) {
  toml::array arr;
  for (int i = 0; i < n; ++i) arr.push_back(v[i]);
  parent_table(root, k).insert_or_assign(k.segments.back(), std::move(arr));
}

// Checks a sampler's key against the base: absent, or an array of `size` numbers.
void check_array_key(const toml::table& base, const Dispersion& d, int size, const Where& w,
                     const std::string& scenario) {
  if (d.key.index >= 0) w.fail("a " + std::to_string(size) + "-vector sampler takes a whole key");
  const toml::node* n = find_node(base, d.key, &w);
  if (n != nullptr && !(n->is_array() && n->as_array()->size() == static_cast<std::size_t>(size)))
    w.fail("is a " + type_name(*n) + " in the base scenario (" + scenario +
           "), the sampler writes " + std::to_string(size) + " numbers");
}

Dispersion parse_dispersion(const std::string& key, const toml::node& node, const Where& w,
                            const toml::table& base, const std::string& scenario) {
  Dispersion d;
  d.line = w.line;
  d.key = parse_key(key, w);
  if (d.key.segments == std::vector<std::string>{"simulation", "seed"})
    w.fail("is set per run by the campaign (s_i) and cannot be dispersed");
  if (!node.is_table())
    w.fail("must be a table (e.g. { dist = \"uniform\", min = 0, max = 1 }), got " +
           type_name(node));
  const toml::table& t = *node.as_table();
  const toml::node* sampler = t.get("sampler");
  if (sampler == nullptr) {
    d.kind = Dispersion::Kind::Scalar;
    d.dist = parse_distribution(reader(&t, w.key, w.file));
    const toml::node* n = find_node(base, d.key, &w);
    if (d.key.index >= 0) {
      const toml::array* a = n != nullptr ? n->as_array() : nullptr;
      if (a == nullptr || static_cast<std::size_t>(d.key.index) >= a->size())
        w.fail("does not exist in the base scenario (" + scenario + "): " +
               (a == nullptr ? std::string("no array ") + d.key.segments.back()
                             : "the array has " + std::to_string(a->size()) + " entries"));
      d.columns.push_back(key);
    } else if (n != nullptr && n->is_table()) {
      w.fail("is a table in the base scenario (" + scenario + "), not a value");
    } else if (n != nullptr && n->is_array()) {
      const toml::array& a = *n->as_array();
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (!a.get(i)->is_number())
          w.fail("is an array of non-numbers in the base scenario (" + scenario + ")");
        d.columns.push_back(key + "[" + std::to_string(i) + "]");
      }
      if (!d.dist.strings.empty()) w.fail("is an array of numbers: a string choice cannot fill it");
    } else {
      d.columns.push_back(key);
    }
    return d;
  }
  TableReader r = reader(&t, w.key, w.file);
  const std::string kind = r.string("sampler");
  if (kind == "tilt") {
    d.kind = Dispersion::Kind::Tilt;
    d.dist = parse_distribution(dist_table(r, "angle_deg"));
    if (!d.dist.strings.empty()) r.fail("angle_deg", "must be numeric");
    check_array_key(base, d, 4, w, scenario);
    for (int i = 0; i < 4; ++i) d.columns.push_back(key + "[" + std::to_string(i) + "]");
    d.columns.push_back(key + ".tilt_deg");
    d.columns.push_back(key + ".axis_deg");
  } else if (kind == "cone_position" || kind == "inertial_velocity") {
    d.x = parse_distribution(dist_table(r, "x"));
    d.y = parse_distribution(dist_table(r, "y"));
    d.z = parse_distribution(dist_table(r, "z"));
    for (const auto* c : {&d.x, &d.y, &d.z})
      if (!c->strings.empty()) w.fail("x, y and z must be numeric");
    check_array_key(base, d, 3, w, scenario);
    for (int i = 0; i < 3; ++i) d.columns.push_back(key + "[" + std::to_string(i) + "]");
    if (kind == "cone_position") {
      d.kind = Dispersion::Kind::ConePosition;
      const toml::node* cn = r.value("cone_deg");
      if (cn == nullptr)
        r.fail("cone_deg", "is required (degrees, or a key such as \"model.glide_slope_deg\")");
      if (cn->is_string()) {
        d.cone_key = parse_key(cn->as_string()->get(), at(r, "cone_deg"));
      } else {
        d.cone_deg = r.number("cone_deg");
        if (!(d.cone_deg > 0.0 && d.cone_deg < 90.0))
          r.fail("cone_deg", "must be in (0, 90), got " + format_number(d.cone_deg));
      }
      d.margin_deg = r.number("margin_deg", 0.0);
      if (!(d.margin_deg >= 0.0))
        r.fail("margin_deg", "must be >= 0, got " + format_number(d.margin_deg));
      if (d.cone_key.segments.empty() && !(d.margin_deg < d.cone_deg))
        r.fail("margin_deg", "must be < cone_deg (" + format_number(d.cone_deg) + "), got " +
                                 format_number(d.margin_deg));
      if (const toml::node* an = r.value("apex")) {
        const toml::array* a = an->as_array();
        if (a == nullptr || a->size() != 3) r.fail("apex", "must be an array of 3 numbers");
        for (int i = 0; i < 3; ++i) {
          const auto v = a->get(static_cast<std::size_t>(i))->value<double>();
          if (!v || !std::isfinite(*v)) r.fail("apex", "must be an array of 3 finite numbers");
          d.apex[i] = *v;
        }
      }
      d.max_attempts = static_cast<int>(r.integer("max_attempts", 1000, 1, 1000000));
    } else {
      d.kind = Dispersion::Kind::InertialVelocity;
      const std::string att = r.string("attitude", std::string("initial.q"));
      if (!att.empty()) d.attitude = parse_key(att, at(r, "attitude"));
      for (int i = 0; i < 3; ++i) d.columns.push_back(key + ".inertial[" + std::to_string(i) + "]");
    }
  } else {
    r.fail("sampler", "is not a known sampler: \"" + kind +
                          "\" (known: \"tilt\", \"cone_position\", \"inertial_velocity\")");
  }
  r.finish();
  return d;
}

std::string cell(double v) {
  return format_number(v);
}

// Applies dispersion d to the sample (drawing from rng), appending its cells.
void apply(const Campaign& c, const Dispersion& d, Rng& rng, long index, Sample& s) {
  const Where w{c.file, d.key.text, d.line};
  const auto run_fail = [&](const std::string& m) {
    w.fail("run " + std::to_string(index) + ": " + m);
  };
  switch (d.kind) {
    case Dispersion::Kind::Scalar: {
      toml::table& parent = parent_table(s.scenario, d.key);
      const std::string& leaf = d.key.segments.back();
      const auto one = [&](toml::array* arr, std::size_t pos) {
        int ci = 0;
        const double v = draw(d.dist, rng, &ci);
        const auto put = [&](auto&& node) {
          if (arr != nullptr)
            arr->replace(arr->cbegin() + static_cast<std::ptrdiff_t>(pos),
                         std::forward<decltype(node)>(node));
          else
            parent.insert_or_assign(leaf, std::forward<decltype(node)>(node));
        };
        if (!d.dist.strings.empty()) {
          const std::string& str = d.dist.strings[static_cast<std::size_t>(ci)];
          put(str);
          s.values.push_back(str);
        } else if (d.dist.kind == Distribution::Kind::Choice && d.dist.integers) {
          put(static_cast<std::int64_t>(v));
          s.values.push_back(std::to_string(static_cast<long long>(v)));
        } else {
          put(v);
          s.values.push_back(cell(v));
        }
      };
      toml::node* n = parent.get(leaf);
      if (d.key.index >= 0) {
        one(n->as_array(), static_cast<std::size_t>(d.key.index));
      } else if (n != nullptr && n->is_array()) {
        toml::array* arr = n->as_array();
        for (std::size_t i = 0; i < arr->size(); ++i) one(arr, i);
      } else {
        one(nullptr, 0);
      }
      return;
    }
    case Dispersion::Kind::Tilt: {
      const double angle = draw(d.dist, rng);
      const double azimuth = 360.0 * rng.uniform();
      const double half = 0.5 * angle * kDeg;
      const double q[4] = {std::cos(half), std::sin(half) * std::cos(azimuth * kDeg),
                           std::sin(half) * std::sin(azimuth * kDeg), 0.0};
      set_array(s.scenario, d.key, q, 4);
      for (double v : q) s.values.push_back(cell(v));
      s.values.push_back(cell(angle));
      s.values.push_back(cell(azimuth));
      return;
    }
    case Dispersion::Kind::ConePosition: {
      double cone = d.cone_deg;
      if (!d.cone_key.segments.empty()) {
        const auto v = number_at(s.scenario, d.cone_key, d.cone_key.index);
        if (!v)
          run_fail("cone_deg names " + d.cone_key.text + ", which is not a number in the sample");
        cone = *v;
      }
      const double limit = (cone - d.margin_deg) * kDeg;
      if (!(limit > 0.0))
        run_fail("the cone half-angle " + format_number(cone) + " deg minus margin_deg " +
                 format_number(d.margin_deg) + " leaves no cone");
      for (int a = 0; a < d.max_attempts; ++a) {
        const double r[3] = {draw(d.x, rng), draw(d.y, rng), draw(d.z, rng)};
        const double dx = r[0] - d.apex[0], dy = r[1] - d.apex[1], dz = r[2] - d.apex[2];
        if (dz > 0.0 && std::atan2(std::hypot(dx, dy), dz) <= limit) {
          set_array(s.scenario, d.key, r, 3);
          for (double v : r) s.values.push_back(cell(v));
          return;
        }
      }
      run_fail("no position inside the " + format_number(cone) + " deg cone with a " +
               format_number(d.margin_deg) + " deg margin after max_attempts = " +
               std::to_string(d.max_attempts) + " draws (widen x, y, z or lower margin_deg)");
      return;
    }
    case Dispersion::Kind::InertialVelocity: {
      const Eigen::Vector3d v_i(draw(d.x, rng), draw(d.y, rng), draw(d.z, rng));
      Eigen::Vector3d v = v_i;
      if (!d.attitude.segments.empty()) {
        Eigen::Vector4d q;
        for (int i = 0; i < 4; ++i) {
          const auto qi = number_at(s.scenario, d.attitude, i);
          if (!qi) run_fail("attitude " + d.attitude.text + " is not a quaternion in the sample");
          q(i) = *qi;
        }
        v = math::dcm(q).transpose() * v_i / q.squaredNorm();  // C_BI v_I (dcm(q) = ‖q‖² R)
      }
      set_array(s.scenario, d.key, v.data(), 3);
      for (int i = 0; i < 3; ++i) s.values.push_back(cell(v(i)));
      for (int i = 0; i < 3; ++i) s.values.push_back(cell(v_i(i)));
      return;
    }
  }
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

}  // namespace

KeepRuns parse_keep_runs(const std::string& text) {
  if (text == "none") return KeepRuns::None;
  if (text == "failed") return KeepRuns::Failed;
  if (text == "all") return KeepRuns::All;
  throw CampaignError("keep_runs must be one of \"none\", \"failed\", \"all\", got \"" + text +
                      "\"");
}

std::string_view to_string(KeepRuns keep) noexcept {
  switch (keep) {
    case KeepRuns::None:
      return "none";
    case KeepRuns::Failed:
      return "failed";
    case KeepRuns::All:
      return "all";
  }
  return "?";
}

ScvxMode parse_scvx_mode(const std::string& text) {
  if (text == "off") return ScvxMode::Off;
  if (text == "viability") return ScvxMode::Viability;
  if (text == "open_loop") return ScvxMode::OpenLoop;
  throw CampaignError("scvx must be one of \"off\", \"viability\", \"open_loop\", got \"" + text +
                      "\"");
}

std::string_view to_string(ScvxMode mode) noexcept {
  switch (mode) {
    case ScvxMode::Off:
      return "off";
    case ScvxMode::Viability:
      return "viability";
    case ScvxMode::OpenLoop:
      return "open_loop";
  }
  return "?";
}

std::uint64_t run_seed(std::uint64_t seed, long index) {
  return sim::derive_seed(seed, static_cast<std::uint64_t>(index)) & 0x7fffffffffffffffULL;
}

Campaign load_campaign(const std::filesystem::path& file) {
  std::string text;
  try {
    text = read_input_file(file, "campaign", kMaxTomlFileBytes);
  } catch (const InputFileError& e) {
    throw CampaignError(e.what());
  }
  return parse_campaign(text, file.string());
}

Campaign parse_campaign(std::string_view text, const std::string& file) {
  if (std::string e = toml_key_depth_error(text, file); !e.empty()) throw CampaignError(e);
  toml::table doc;
  try {
    doc = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw CampaignError(file + ":" + std::to_string(e.source().begin.line) + ":" +
                        std::to_string(e.source().begin.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }
  Campaign c;
  c.file = file;
  for (auto&& [k, v] : doc)
    if (k.str() != "campaign" && k.str() != "dispersions")
      throw CampaignError(line_prefix(file, std::max(node_line(v), 1)) + ": " +
                          std::string(k.str()) +
                          ": is not a known table of a campaign (known: [campaign], "
                          "[dispersions])");
  const toml::table* ct = doc["campaign"].as_table();
  if (ct == nullptr)
    throw CampaignError(
        line_prefix(file, doc.get("campaign") != nullptr
                              ? std::max(node_line(*doc.get("campaign")), 1)
                              : 1) +
        ": campaign: " +
        (doc.get("campaign") != nullptr ? "must be a table" : "is required (a table)"));
  TableReader r = reader(ct, "campaign", file);
  c.name = r.string("name", std::filesystem::path(file).stem().string());
  if (c.name.empty() || c.name.find_first_of("/\\") != std::string::npos || c.name == "." ||
      c.name == "..")
    r.fail("name", "must be a plain name (it names the output folder), got \"" + c.name + "\"");
  const std::string scenario = r.string("scenario");
  std::filesystem::path sp(scenario);
  if (sp.is_relative()) sp = std::filesystem::path(file).parent_path() / sp;
  c.scenario_file = sp.lexically_normal().string();
  c.runs = r.integer("runs", 100, 1, kMaxCampaignRuns);
  c.seed = static_cast<std::uint64_t>(r.integer("seed", 0, 0));
  c.out_dir = r.string("out", "results/" + c.name);
  if (c.out_dir.empty()) r.fail("out", "must not be empty");
  const std::string keep = r.string("keep_runs", std::string("failed"));
  try {
    c.keep_runs = parse_keep_runs(keep);
  } catch (const CampaignError& e) {
    r.fail("keep_runs", std::string(e.what()).substr(std::string("keep_runs ").size()));
  }
  const std::string scvx = r.string("scvx", std::string("off"));
  try {
    c.scvx = parse_scvx_mode(scvx);
  } catch (const CampaignError& e) {
    r.fail("scvx", std::string(e.what()).substr(std::string("scvx ").size()));
  }
  c.scvx_line = r.line("scvx");
  c.scvx_nodes = static_cast<int>(r.integer("scvx_nodes", 50, 3, kMaxScvxNodes));
  r.finish();

  std::string stext;
  try {
    stext = read_input_file(c.scenario_file, "scenario", kMaxTomlFileBytes);
  } catch (const InputFileError& e) {
    r.fail("scenario", std::string("the base scenario: ") + e.what());
  }
  if (std::string e = toml_key_depth_error(stext, c.scenario_file); !e.empty())
    throw CampaignError(e);
  try {
    c.base = toml::parse(stext, c.scenario_file);
  } catch (const toml::parse_error& e) {
    throw CampaignError(c.scenario_file + ":" + std::to_string(e.source().begin.line) + ":" +
                        std::to_string(e.source().begin.column) +
                        ": TOML syntax error: " + std::string(e.description()));
  }

  if (const toml::node* dn = doc.get("dispersions")) {
    if (!dn->is_table())
      throw CampaignError(line_prefix(file, std::max(node_line(*dn), 1)) +
                          ": dispersions: must be a table");
    for (auto&& [k, v] : *dn->as_table()) {
      const std::string key(k.str());
      const int line = node_line(v) > 0 ? node_line(v) : static_cast<int>(k.source().begin.line);
      c.dispersions.push_back(
          parse_dispersion(key, v, Where{file, key, line}, c.base, c.scenario_file));
    }
  }
  // Application order: plain values first (a sampler may read one, e.g. the glide slope),
  // then attitudes, positions, velocities (which read the attitude); by key within a kind.
  std::stable_sort(c.dispersions.begin(), c.dispersions.end(),
                   [](const Dispersion& a, const Dispersion& b) { return a.kind < b.kind; });
  for (std::size_t i = 0; i < c.dispersions.size(); ++i)
    for (std::size_t j = i + 1; j < c.dispersions.size(); ++j) {
      const KeyPath &a = c.dispersions[i].key, &b = c.dispersions[j].key;
      if (a.segments == b.segments && (a.index < 0 || b.index < 0 || a.index == b.index))
        Where{file, b.text, c.dispersions[j].line}.fail("overlaps the dispersion of " + a.text);
    }
  for (const auto& d : c.dispersions)
    c.columns.insert(c.columns.end(), d.columns.begin(), d.columns.end());
  return c;
}

Sample draw_sample(const Campaign& c, long index) {
  Sample s;
  s.seed = run_seed(c.seed, index);
  s.scenario = c.base;
  // Each dispersion draws from its own stream, derived from the run's seed and its key, so a
  // key's values do not depend on which other keys a campaign disperses: two campaigns that
  // differ by one dispersion (e.g. the controller mode) fly the same starts run by run.
  for (const auto& d : c.dispersions) {
    Rng rng(sim::derive_seed(s.seed, key_stream(d.key.text)));
    apply(c, d, rng, index, s);
  }
  parent_table(s.scenario, KeyPath{{"simulation", "seed"}, -1, "simulation.seed"})
      .insert_or_assign("seed", static_cast<std::int64_t>(s.seed));
  return s;
}

void precheck_campaign(const Campaign& c) {
  Sample first;
  for (long i = 0; i < c.runs; ++i) {
    Sample s = draw_sample(c, i);
    if (i == 0) first = std::move(s);
  }
  std::string model;
  try {
    model = parse_scenario(first.scenario, c.scenario_file).model;
  } catch (const ScenarioError& whole) {
    // The base itself?
    toml::table base = c.base;
    try {
      (void)parse_scenario(base, c.scenario_file);
    } catch (const ScenarioError& e) {
      throw CampaignError(std::string(e.what()) + " (in the base scenario of " + c.file + ")");
    }
    // Which dispersion: run 0's value of each alone on the base.
    std::size_t col = 0;
    for (const auto& d : c.dispersions) {
      toml::table t = c.base;
      const toml::node* sampled = find_node(first.scenario, d.key, nullptr);
      const bool absent = find_node(c.base, d.key, nullptr) == nullptr;
      if (sampled != nullptr) {
        toml::table& parent = parent_table(t, d.key);
        parent.insert_or_assign(d.key.segments.back(), *sampled);
      }
      std::string shown;
      for (std::size_t k = 0; k < d.columns.size(); ++k)
        shown += (k == 0 ? "" : ", ") + d.columns[k] + " = " + first.values[col + k];
      col += d.columns.size();
      try {
        (void)parse_scenario(t, c.scenario_file);
      } catch (const ScenarioError& e) {
        const Where w{c.file, d.key.text, d.line};
        if (absent)
          w.fail("is not in the base scenario (" + c.scenario_file +
                 ") and the scenario does not accept it (run 0: " + shown + "): " + e.what());
        w.fail("the scenario rejects run 0's value (" + shown + "): " + e.what());
      }
    }
    // No dispersion alone: their combination (reported at the first one).
    const Where w{c.file, "dispersions", c.dispersions.empty() ? 1 : c.dispersions.front().line};
    w.fail("run 0: the scenario rejects the combined sample: " + std::string(whole.what()));
  }
  if (c.scvx != ScvxMode::Off && model != "rocket6dof")
    throw CampaignError((c.scvx_line > 0 ? line_prefix(c.file, c.scvx_line) + ": campaign.scvx"
                                         : std::string("--scvx")) +
                        ": \"" + std::string(to_string(c.scvx)) +
                        "\" needs a rocket6dof base scenario (SCvx lands the rocket), " +
                        c.scenario_file + " is model \"" + model + "\"");
}

nlohmann::json to_json(const RunResult& r) {
  const auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(format_number(v));
  };
  nlohmann::json j{{"index", r.index},
                   {"seed", r.seed},
                   {"values", r.values},
                   {"outcome", r.outcome},
                   {"safe", r.safe},
                   {"reason", r.reason},
                   {"first_failure_time", num(r.first_failure_time)},
                   {"first_failure_status", r.first_failure_status},
                   {"first_failure_message", r.first_failure_message},
                   {"final_time", num(r.final_time)},
                   {"fuel", num(r.fuel)},
                   {"landing_error", num(r.landing_error)},
                   {"touchdown_speed", num(r.touchdown_speed)},
                   {"landing_x", num(r.landing_x)},
                   {"landing_y", num(r.landing_y)},
                   {"safety", r.safety},
                   {"min_at_steps", nlohmann::json::array()},
                   {"min_at_substeps", nlohmann::json::array()},
                   {"steps", r.steps},
                   {"infeasible_steps", r.infeasible_steps},
                   {"failed_steps", r.failed_steps},
                   {"fallback_steps", r.fallback_steps},
                   {"policy_steps", r.policy_steps},
                   {"scvx_status", r.scvx_status},
                   {"viable", r.viable},
                   {"scvx_iterations", r.scvx_iterations},
                   {"scvx_method", r.scvx_method},
                   {"scvx_t_f", num(r.scvx_t_f)},
                   {"scvx_fuel", num(r.scvx_fuel)},
                   {"scvx_worst_margin", num(r.scvx_worst_margin)},
                   {"scvx_worst_constraint", r.scvx_worst_constraint},
                   {"scvx_node_margin", num(r.scvx_node_margin)},
                   {"scvx_nu", num(r.scvx_nu)},
                   {"scvx_terminal_error", num(r.scvx_terminal_error)},
                   {"scvx_time_s", num(r.scvx_time_s)},
                   {"open_loop_outcome", r.open_loop_outcome},
                   {"open_loop_safe", r.open_loop_safe},
                   {"open_loop_t_f", num(r.open_loop_t_f)},
                   {"open_loop_fuel", num(r.open_loop_fuel)},
                   {"open_loop_landing_error", num(r.open_loop_landing_error)},
                   {"open_loop_touchdown_speed", num(r.open_loop_touchdown_speed)},
                   {"open_loop_min_h", num(r.open_loop_min_h)},
                   {"open_loop_violated", r.open_loop_violated},
                   {"open_loop_reason", r.open_loop_reason},
                   {"run_csv", r.run_csv},
                   {"run_summary", r.run_summary}};
  for (double v : r.min_at_steps) j["min_at_steps"].push_back(num(v));
  for (double v : r.min_at_substeps) j["min_at_substeps"].push_back(num(v));
  return j;
}

RunResult run_result_from_json(const nlohmann::json& j) {
  const auto num = [](const nlohmann::json& v) {
    return v.is_string() ? std::stod(v.get<std::string>()) : v.get<double>();
  };
  RunResult r;
  r.index = j.at("index").get<long>();
  r.seed = j.at("seed").get<std::uint64_t>();
  r.values = j.at("values").get<std::vector<std::string>>();
  r.outcome = j.at("outcome").get<std::string>();
  r.safe = j.at("safe").get<bool>();
  r.reason = j.at("reason").get<std::string>();
  r.first_failure_time = num(j.at("first_failure_time"));
  r.first_failure_status = j.at("first_failure_status").get<std::string>();
  r.first_failure_message = j.at("first_failure_message").get<std::string>();
  r.final_time = num(j.at("final_time"));
  r.fuel = num(j.at("fuel"));
  r.landing_error = num(j.at("landing_error"));
  r.touchdown_speed = num(j.at("touchdown_speed"));
  r.landing_x = num(j.at("landing_x"));
  r.landing_y = num(j.at("landing_y"));
  r.safety = j.at("safety").get<std::vector<std::string>>();
  for (const auto& v : j.at("min_at_steps")) r.min_at_steps.push_back(num(v));
  for (const auto& v : j.at("min_at_substeps")) r.min_at_substeps.push_back(num(v));
  r.steps = j.at("steps").get<long>();
  r.infeasible_steps = j.at("infeasible_steps").get<long>();
  r.failed_steps = j.at("failed_steps").get<long>();
  r.fallback_steps = j.at("fallback_steps").get<long>();
  r.policy_steps = j.at("policy_steps").get<long>();
  r.scvx_status = j.at("scvx_status").get<std::string>();
  r.viable = j.at("viable").get<bool>();
  r.scvx_iterations = j.at("scvx_iterations").get<int>();
  r.scvx_method = j.at("scvx_method").get<std::string>();
  r.scvx_t_f = num(j.at("scvx_t_f"));
  r.scvx_fuel = num(j.at("scvx_fuel"));
  r.scvx_worst_margin = num(j.at("scvx_worst_margin"));
  r.scvx_worst_constraint = j.at("scvx_worst_constraint").get<std::string>();
  r.scvx_node_margin = num(j.at("scvx_node_margin"));
  r.scvx_nu = num(j.at("scvx_nu"));
  r.scvx_terminal_error = num(j.at("scvx_terminal_error"));
  r.scvx_time_s = num(j.at("scvx_time_s"));
  r.open_loop_outcome = j.at("open_loop_outcome").get<std::string>();
  r.open_loop_safe = j.at("open_loop_safe").get<bool>();
  r.open_loop_t_f = num(j.at("open_loop_t_f"));
  r.open_loop_fuel = num(j.at("open_loop_fuel"));
  r.open_loop_landing_error = num(j.at("open_loop_landing_error"));
  r.open_loop_touchdown_speed = num(j.at("open_loop_touchdown_speed"));
  r.open_loop_min_h = num(j.at("open_loop_min_h"));
  r.open_loop_violated = j.at("open_loop_violated").get<std::string>();
  r.open_loop_reason = j.at("open_loop_reason").get<std::string>();
  r.run_csv = j.at("run_csv").get<std::string>();
  r.run_summary = j.at("run_summary").get<std::string>();
  return r;
}

namespace {
// A step whose input came from the law's own fallback chain (e.g. the rocket's relaxed program
// or its thrust limits), and one on which the loop's failure policy acted instead.
bool is_fallback_step(const sim::RunLog& log, std::size_t k) {
  return log.action[k] == sim::PolicyAction::LawFallback;
}
bool is_policy_step(const sim::RunLog& log, std::size_t k) {
  return log.action[k] != sim::PolicyAction::None && !is_fallback_step(log, k);
}

// The figures of a finished flight that the campaign records for the controller's run and
// for the open-loop playback alike.
struct Flight {
  std::string outcome;
  bool safe = false;
  double t_f = kNaN, fuel = kNaN, landing_error = kNaN, touchdown_speed = kNaN;
  double landing_x = kNaN, landing_y = kNaN;
};
Flight flight_figures(const sim::ClosedLoop& loop, const sim::RunSummary& sum) {
  Flight f;
  f.outcome = std::string(sim::to_string(sum.outcome));
  f.t_f = sum.final_time;
  bool margins_ok = true;
  // NaN counts as a violation (a safety function that could not be evaluated).
  for (const auto& m : sum.safety)
    margins_ok = margins_ok && m.at_steps.value >= 0.0 && m.at_substeps.value >= 0.0;
  f.safe = (f.outcome == "landed" || f.outcome == "converged") && margins_ok;
  const sim::SignalLayout& L = loop.layout();
  const sim::StateGroup *gm = L.group("m"), *gr = L.group("r"), *gv = L.group("v");
  if (gm != nullptr && gr != nullptr && gv != nullptr && gr->size == 3 && gv->size == 3) {
    const RocketRunMetrics m = rocket_run_metrics(L, loop.log(), sum, loop.settings());
    f.fuel = m.fuel_used;
    f.landing_error = m.landing_error;
    f.touchdown_speed = m.touchdown_speed;
    Eigen::Vector2d r_f = Eigen::Vector2d::Zero();
    if (loop.settings().target.size() == sum.final_state.size())
      r_f = loop.settings().target.segment<2>(gr->offset);
    f.landing_x = sum.final_state(gr->offset) - r_f(0);
    f.landing_y = sum.final_state(gr->offset + 1) - r_f(1);
  }
  return f;
}

// The controller's safety functions with the glide slope not counted within `radius` of the
// pad (the open-loop playback's judge, see scvx_for_run).
class PadExemptSafety final : public sim::ControlLaw {
 public:
  PadExemptSafety(sim::ControlLaw& law, const Eigen::Vector3d& r_f, double radius)
      : law_(law), r_f_(r_f), radius_(radius) {
    const auto& names = law.layout().cbf;
    const auto it = std::find(names.begin(), names.end(), "glide_slope");
    glide_ = it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
  const sim::LawLayout& layout() const noexcept override { return law_.layout(); }
  void control(double, const Eigen::VectorXd&, Eigen::VectorXd& u,
               sim::StepReport& report) noexcept override {
    u.setZero();
    report.status = sim::StepStatus::Ok;
  }
  void safety(double t, const Eigen::VectorXd& x, Eigen::VectorXd& h) noexcept override {
    law_.safety(t, x, h);
    if (glide_ >= 0 && (x.segment<3>(models::Rocket6DoF::kPosition) - r_f_).norm() < radius_)
      h(glide_) = std::numeric_limits<double>::infinity();
  }
  void reset(const Eigen::VectorXd& x0) override { law_.reset(x0); }
  int state_dim() const noexcept override { return law_.state_dim(); }

 private:
  sim::ControlLaw& law_;
  Eigen::Vector3d r_f_;
  double radius_;
  int glide_ = -1;
};

// SCvx from the run's start (and, OpenLoop, its plan flown through the run's parts).
void scvx_for_run(const Campaign& c, Scenario& sc, RunResult& out) {
  const auto* rs = std::any_cast<RocketModelSettings>(&sc.model_settings);
  if (rs == nullptr) {
    out.scvx_status = "invalid_problem: not a rocket6dof scenario";
    return;
  }
  ScvxViability v;
  try {
    v = rocket_scvx_viability_either(rocket_scvx_problem(*rs, sc.x0), c.scvx_nodes);
  } catch (const std::exception& e) {
    v.status_text = std::string("invalid_problem: ") + e.what();
  }
  out.scvx_method = v.method;
  out.scvx_status = v.status_text;
  out.viable = v.viable;
  out.scvx_iterations = v.iterations;
  out.scvx_t_f = v.t_f;
  out.scvx_fuel = v.fuel;
  out.scvx_worst_margin = v.worst_margin;
  out.scvx_node_margin = v.node_margin;
  out.scvx_nu = v.nu_norm1;
  out.scvx_worst_constraint = v.worst_constraint;
  out.scvx_terminal_error = v.terminal_error;
  out.scvx_time_s = v.time_s;
  if (c.scvx != ScvxMode::OpenLoop) return;
  if (!v.plan_available()) {
    out.open_loop_outcome = "no_plan";
    return;
  }
  // The same plant, events, disturbance and sensing as the controller's run (setup resets the
  // disturbance and sensing streams: the same gusts); the controller only judges safety.
  // The loop holds each control step's input over dt: sampling the FOH at mid-period makes
  // each held value the plan's mean over that period (for a linear segment), so the played
  // impulse matches the plan's. The plan ends at its touchdown (r_f at v_f on the ground),
  // where the engine is cut; the playback is judged at ground contact, with the same landing
  // thresholds (the arrival event, ‖r − r_f‖ < stop_epsilon, would judge the plan where it is
  // still braking), and the glide slope is not judged inside that stop_epsilon ball, which the
  // controller's run never enters (its run ends at arrival).
  PadExemptSafety judge(*sc.parts.law, rs->controller.guidance.r_f, rs->landing.stop_epsilon);
  sim::InputSequenceLaw plan(v.node_times, v.inputs,
                             {.hold = sim::InputHold::FirstOrder,
                              .sample_offset = 0.5 * sc.loop.dt,
                              .zero_after_end = true},
                             &judge);
  sim::LoopSettings settings = sc.loop;
  const sim::EventRule* events = sc.parts.events.get();
  if (events != nullptr) {
    const auto& names = events->names();
    const auto it = std::find(names.begin(), names.end(), "ground");
    if (it != names.end()) {
      settings.stop_on_all_events = false;
      settings.stop_events = {static_cast<int>(it - names.begin())};
    }
  }
  sim::LoopParts parts = sc.parts.view();
  parts.law = &plan;
  sim::ClosedLoop loop;
  loop.setup(parts, settings, sc.x0);
  while (loop.step()) {
  }
  const sim::RunSummary sum = loop.summary();
  const Flight f = flight_figures(loop, sum);
  out.open_loop_reason = sum.reason;
  out.open_loop_outcome = f.outcome;
  out.open_loop_safe = f.safe;
  out.open_loop_t_f = f.t_f;
  out.open_loop_fuel = f.fuel;
  out.open_loop_landing_error = f.landing_error;
  out.open_loop_touchdown_speed = f.touchdown_speed;
  out.open_loop_min_h = std::numeric_limits<double>::infinity();
  for (const auto& m : sum.safety)
    for (double h : {m.at_steps.value, m.at_substeps.value})
      if (!(h >= out.open_loop_min_h)) out.open_loop_min_h = h;
  for (const auto& n : sum.violated)
    out.open_loop_violated += (out.open_loop_violated.empty() ? "" : ";") + n;
}
}  // namespace

RunResult run_campaign_run(const Campaign& c, long index, KeepRuns keep) {
  RunResult out;
  out.index = index;
  out.first_failure_time = out.final_time = out.fuel = out.landing_error = out.touchdown_speed =
      out.landing_x = out.landing_y = kNaN;
  out.scvx_t_f = out.scvx_fuel = out.scvx_worst_margin = out.scvx_node_margin = out.scvx_nu =
      out.scvx_terminal_error = out.scvx_time_s = out.open_loop_t_f = out.open_loop_fuel =
          out.open_loop_landing_error = out.open_loop_touchdown_speed = out.open_loop_min_h = kNaN;
  Sample s;
  try {
    s = draw_sample(c, index);
  } catch (const CampaignError& e) {
    out.outcome = "rejected";
    out.reason = e.what();
    out.seed = run_seed(c.seed, index);
    return out;
  }
  out.seed = s.seed;
  out.values = s.values;
  Scenario sc;
  sim::ClosedLoop loop;
  try {
    sc = parse_scenario(s.scenario, c.scenario_file);
    loop.setup(sc.parts.view(), sc.loop, sc.x0);
  } catch (const std::exception& e) {
    out.outcome = "rejected";
    out.reason = "run " + std::to_string(index) + ": " + e.what();
    return out;
  }
  while (loop.step()) {
    const sim::RunLog& log = loop.log();
    const auto k = static_cast<std::size_t>(log.rows - 1);
    if (std::isnan(out.first_failure_time) && !sim::is_ok(log.status[k])) {
      out.first_failure_time = log.time(static_cast<Eigen::Index>(k));
      out.first_failure_status = std::string(sim::to_string(log.status[k]));
      out.first_failure_message = std::string(sc.parts.law->latest_message());
    }
  }
  const sim::RunSummary sum = loop.summary();
  const sim::RunLog& log = loop.log();
  const Flight f = flight_figures(loop, sum);
  out.outcome = f.outcome;
  out.safe = f.safe;
  out.reason = sum.reason;
  out.final_time = sum.final_time;
  out.steps = static_cast<long>(sum.steps);
  for (const auto& m : sum.safety) {
    out.safety.push_back(m.name);
    out.min_at_steps.push_back(m.at_steps.value);
    out.min_at_substeps.push_back(m.at_substeps.value);
  }
  out.infeasible_steps = sum.status_counts[static_cast<std::size_t>(sim::StepStatus::Infeasible)];
  for (Eigen::Index k = 0; k < log.rows; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    if (!sim::is_ok(log.status[kk])) ++out.failed_steps;
    if (is_fallback_step(log, kk)) ++out.fallback_steps;
    if (is_policy_step(log, kk)) ++out.policy_steps;
  }
  out.fuel = f.fuel;
  out.landing_error = f.landing_error;
  out.touchdown_speed = f.touchdown_speed;
  out.landing_x = f.landing_x;
  out.landing_y = f.landing_y;
  const sim::SignalLayout& L = loop.layout();
  if (keep == KeepRuns::All || (keep == KeepRuns::Failed && !out.safe)) {
    const RunInfo info{sc.name, sc.file, sc.model, sc.controller_mode, sc.description};
    out.run_csv = run_csv(L, log);
    out.run_summary = run_summary_json(info, L, sum, loop.settings()).dump(2) + "\n";
  }
  // After the controller's run: the open-loop playback re-uses its parts.
  if (c.scvx != ScvxMode::Off) scvx_for_run(c, sc, out);
  return out;
}

std::vector<long> all_indices(const Campaign& c) {
  std::vector<long> v(static_cast<std::size_t>(c.runs));
  for (long i = 0; i < c.runs; ++i) v[static_cast<std::size_t>(i)] = i;
  return v;
}

std::vector<RunResult> run_campaign_threads(const Campaign& c, const std::vector<long>& indices,
                                            int threads, KeepRuns keep,
                                            const std::atomic<bool>& stop,
                                            const std::function<void(long, long)>& progress) {
  threads = std::max(
      1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(1, indices.size()))));
  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0}, safe{0};
  std::atomic<int> running{threads};
  std::vector<std::vector<RunResult>> per(static_cast<std::size_t>(threads));
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&, t] {
      auto& mine = per[static_cast<std::size_t>(t)];
      while (!stop.load()) {
        const std::size_t k = next.fetch_add(1);
        if (k >= indices.size()) break;
        RunResult r;
        try {
          r = run_campaign_run(c, indices[k], keep);
        } catch (const std::exception& e) {
          r = RunResult{};
          r.index = indices[k];
          r.seed = run_seed(c.seed, indices[k]);
          r.outcome = "rejected";
          r.reason = "run " + std::to_string(indices[k]) + ": " + e.what();
        }
        safe += r.safe ? 1 : 0;
        mine.push_back(std::move(r));
        ++done;
      }
      --running;
    });
  }
  auto last = std::chrono::steady_clock::now();
  while (running.load() > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    if (progress && now - last >= std::chrono::milliseconds(200)) {
      progress(done.load(), safe.load());
      last = now;
    }
  }
  for (auto& w : workers) w.join();
  if (progress) progress(done.load(), safe.load());
  std::vector<RunResult> rows;
  for (auto& v : per)
    for (auto& r : v) rows.push_back(std::move(r));
  std::sort(rows.begin(), rows.end(),
            [](const RunResult& a, const RunResult& b) { return a.index < b.index; });
  return rows;
}

namespace {
std::vector<std::string> safety_names(const std::vector<RunResult>& rows) {
  std::vector<std::string> names;
  for (const auto& r : rows)
    for (const auto& n : r.safety)
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  return names;
}
}  // namespace

std::string campaign_csv(const Campaign& c, const std::vector<RunResult>& rows_in) {
  std::vector<const RunResult*> rows;
  for (const auto& r : rows_in) rows.push_back(&r);
  std::sort(rows.begin(), rows.end(),
            [](const RunResult* a, const RunResult* b) { return a->index < b->index; });
  const std::vector<std::string> names = safety_names(rows_in);
  std::string out = "index,seed";
  for (const auto& col : c.columns) out += "," + csv_field(col);
  out +=
      ",outcome,safe,reason,first_failure_time,first_failure_status,first_failure_message,t_f,"
      "fuel,landing_error,touchdown_speed,landing_x,landing_y";
  // Appends (not `"," + std::string&&`): GCC 12 reports a false -Wrestrict for those.
  const auto add = [&out](const std::string& field) {
    out += ',';
    out += field;
  };
  for (const auto& n : names) add(csv_field("min_h_steps." + n));
  for (const auto& n : names) add(csv_field("min_h_substeps." + n));
  out +=
      ",steps,infeasible_steps,failed_steps,fallback_steps,policy_steps,scvx_status,viable,scvx_"
      "iterations,scvx_method,"
      "scvx_nu,scvx_t_f,scvx_fuel,scvx_node_margin,scvx_worst_margin,scvx_worst_constraint,"
      "scvx_terminal_error,"
      "open_loop_outcome,open_loop_safe,open_loop_t_f,open_loop_fuel,open_loop_landing_error,"
      "open_loop_touchdown_speed,open_loop_min_h,open_loop_violated,open_loop_reason\n";
  for (const RunResult* r : rows) {
    out += std::to_string(r->index);
    add(std::to_string(r->seed));
    for (std::size_t i = 0; i < c.columns.size(); ++i)
      add(i < r->values.size() ? csv_field(r->values[i]) : std::string("nan"));
    add(r->outcome);
    add(r->safe ? "1" : "0");
    add(csv_field(r->reason));
    add(cell(r->first_failure_time));
    add(csv_field(r->first_failure_status));
    add(csv_field(r->first_failure_message));
    for (double v :
         {r->final_time, r->fuel, r->landing_error, r->touchdown_speed, r->landing_x, r->landing_y})
      add(cell(v));
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& n : names) {
        const auto it = std::find(r->safety.begin(), r->safety.end(), n);
        const auto k = static_cast<std::size_t>(it - r->safety.begin());
        add(it == r->safety.end() ? std::string("nan")
                                  : cell(pass == 0 ? r->min_at_steps[k] : r->min_at_substeps[k]));
      }
    for (long v :
         {r->steps, r->infeasible_steps, r->failed_steps, r->fallback_steps, r->policy_steps})
      add(std::to_string(v));
    // SCvx cells: empty when not computed (scvx off, or a rejected run).
    const bool scvx = !r->scvx_status.empty();
    add(csv_field(r->scvx_status));
    add(scvx ? (r->viable ? "1" : "0") : "");
    add(scvx ? std::to_string(r->scvx_iterations) : "");
    add(r->scvx_method);
    for (double v :
         {r->scvx_nu, r->scvx_t_f, r->scvx_fuel, r->scvx_node_margin, r->scvx_worst_margin})
      add(scvx ? cell(v) : "");
    add(csv_field(r->scvx_worst_constraint));
    add(scvx ? cell(r->scvx_terminal_error) : "");
    const bool flown = !r->open_loop_outcome.empty();
    add(r->open_loop_outcome);
    add(flown ? (r->open_loop_safe ? "1" : "0") : "");
    for (double v : {r->open_loop_t_f, r->open_loop_fuel, r->open_loop_landing_error,
                     r->open_loop_touchdown_speed, r->open_loop_min_h})
      add(flown ? cell(v) : "");
    add(csv_field(r->open_loop_violated));
    add(csv_field(r->open_loop_reason));
    out += '\n';
  }
  return out;
}

std::pair<double, double> wilson_interval(long k, long n, double z) {
  if (n <= 0) return {kNaN, kNaN};
  const double p = static_cast<double>(k) / static_cast<double>(n);
  const double nn = static_cast<double>(n);
  const double denom = 1.0 + z * z / nn;
  const double centre = (p + z * z / (2.0 * nn)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json campaign_summary(const Campaign& c, const std::vector<RunResult>& rows,
                                const CampaignExecution& exec) {
  using nlohmann::json;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const long total = exec.total > 0 ? exec.total : c.runs;
  json outcomes = json::object();
  long safe = 0;
  std::vector<double> tf, fuel, err;
  for (const auto& r : rows) {
    outcomes[r.outcome] = outcomes.value(r.outcome, 0L) + 1;
    if (!r.safe) continue;
    ++safe;
    tf.push_back(r.final_time);
    fuel.push_back(r.fuel);
    err.push_back(r.landing_error);
  }
  const auto stats = [&](const std::vector<double>& v) {
    return json{{"min", num(percentile(v, 0))},
                {"p5", num(percentile(v, 5))},
                {"p50", num(percentile(v, 50))},
                {"p95", num(percentile(v, 95))},
                {"max", num(percentile(v, 100))}};
  };
  const long done = static_cast<long>(rows.size());
  const auto [lo, hi] = wilson_interval(safe, done);
  json dispersions = json::array();
  for (const auto& d : c.dispersions)
    dispersions.push_back({{"key", d.key.text}, {"columns", d.columns}});
  const auto rate = [&](long k, long n) {
    const auto [a, b] = wilson_interval(k, n);
    return json{
        {"safe", k},
        {"runs", n},
        {"rate", n > 0 ? json(static_cast<double>(k) / static_cast<double>(n)) : json(nullptr)},
        {"wilson95", {num(a), num(b)}}};
  };
  json scvx_block;
  double scvx_time = 0.0;
  if (c.scvx != ScvxMode::Off) {
    json statuses = json::object(), methods = json::object();
    json non_viable_outcomes = json::object();
    json ol_outcomes = json::object(), non_viable_indices = json::array();
    long viable = 0, safe_viable = 0, nv_safe = 0, nv_fallback_runs = 0, nv_fallback_steps = 0;
    long ol_safe = 0, ol_safe_viable = 0;
    std::vector<double> plan_tf, plan_fuel, ol_tf, ol_fuel, ol_err;
    for (const auto& r : rows) {
      const std::string st = r.scvx_status.empty() ? "not_computed" : r.scvx_status;
      statuses[st] = statuses.value(st, 0L) + 1;
      if (!r.scvx_method.empty()) methods[r.scvx_method] = methods.value(r.scvx_method, 0L) + 1;
      scvx_time += std::isfinite(r.scvx_time_s) ? r.scvx_time_s : 0.0;
      if (r.viable) {
        ++viable;
        safe_viable += r.safe ? 1 : 0;
        ol_safe_viable += r.open_loop_safe ? 1 : 0;
        plan_tf.push_back(r.scvx_t_f);
        plan_fuel.push_back(r.scvx_fuel);
      } else {
        non_viable_indices.push_back(r.index);
        non_viable_outcomes[r.outcome] = non_viable_outcomes.value(r.outcome, 0L) + 1;
        nv_safe += r.safe ? 1 : 0;
        nv_fallback_runs += r.fallback_steps > 0 ? 1 : 0;
        nv_fallback_steps += r.fallback_steps;
      }
      if (c.scvx == ScvxMode::OpenLoop) {
        const std::string o = r.open_loop_outcome.empty() ? "not_flown" : r.open_loop_outcome;
        ol_outcomes[o] = ol_outcomes.value(o, 0L) + 1;
        if (r.open_loop_safe) {
          ++ol_safe;
          ol_tf.push_back(r.open_loop_t_f);
          ol_fuel.push_back(r.open_loop_fuel);
          ol_err.push_back(r.open_loop_landing_error);
        }
      }
    }
    scvx_block =
        json{{"mode", std::string(to_string(c.scvx))},
             {"nodes", c.scvx_nodes},
             {"statuses", statuses},
             {"methods", methods},
             {"viable", viable},
             {"non_viable", done - viable},
             {"safe_all_starts", rate(safe, done)},
             {"safe_viable_starts", rate(safe_viable, viable)},
             {"non_viable_runs",
              {{"count", done - viable},
               {"safe", nv_safe},
               {"outcomes", non_viable_outcomes},
               {"runs_with_fallback_steps", nv_fallback_runs},
               {"fallback_steps", nv_fallback_steps},
               {"indices", non_viable_indices}}},
             {"plan_viable_starts", {{"t_f", stats(plan_tf)}, {"fuel", stats(plan_fuel)}}}};
    if (c.scvx == ScvxMode::OpenLoop)
      scvx_block["open_loop"] = json{
          {"input", "the plan's first-order hold sampled at each control step, held over dt"},
          {"outcomes", ol_outcomes},
          {"safe_all_starts", rate(ol_safe, done)},
          {"safe_viable_starts", rate(ol_safe_viable, viable)},
          {"safe_runs",
           {{"t_f", stats(ol_tf)}, {"fuel", stats(ol_fuel)}, {"landing_error", stats(ol_err)}}}};
  }
  json out = json{
      {"campaign",
       {{"name", c.name},
        {"file", c.file},
        {"scenario", c.scenario_file},
        {"runs", total},
        {"seed", c.seed},
        {"keep_runs", std::string(to_string(exec.keep_runs))},
        {"dispersions", dispersions}}},
      {"runs_done", done},
      {"runs_total", total},
      {"interrupted", exec.interrupted},
      {"outcomes", outcomes},
      {"safe", safe},
      {"safe_rate",
       done > 0 ? json(static_cast<double>(safe) / static_cast<double>(done)) : json(nullptr)},
      {"safe_rate_wilson95", {num(lo), num(hi)}},
      {"safe_runs", {{"t_f", stats(tf)}, {"fuel", stats(fuel)}, {"landing_error", stats(err)}}},
      {"execution",
       {{"threads", exec.threads},
        {"ranks", exec.ranks},
        {"wall_time_s", exec.wall_time_s},
        {"runs_per_s", exec.wall_time_s > 0.0 ? json(static_cast<double>(done) / exec.wall_time_s)
                                              : json(nullptr)}}}};
  out["campaign"]["scvx"] = std::string(to_string(c.scvx));
  if (c.scvx != ScvxMode::Off) {
    out["scvx"] = scvx_block;
    out["execution"]["scvx_time_s"] = scvx_time;
    out["execution"]["scvx_time_per_run_s"] =
        done > 0 ? json(scvx_time / static_cast<double>(done)) : json(nullptr);
  }
  return out;
}

const OutputKind& campaign_output_kind() {
  static const OutputKind kind{"hoclbf campaign",
                               {"campaign.csv", "summary.json", "runs", "campaign_*"}};
  return kind;
}

void prepare_campaign_dir(const std::filesystem::path& dir, bool force) {
  try {
    check_output_folder(dir, campaign_output_kind(), force);
  } catch (const std::runtime_error& e) {
    throw CampaignError(e.what());
  }
}

void write_campaign_outputs(const std::filesystem::path& dir, const Campaign& c,
                            const std::vector<RunResult>& rows, const CampaignExecution& exec,
                            bool force) {
  const std::string csv = campaign_csv(c, rows);
  const std::string sum = campaign_summary(c, rows, exec).dump(2) + "\n";
  std::vector<OutputFile> files;
  for (const auto& r : rows) {
    if (r.run_csv.empty()) continue;
    const std::string rd = "runs/" + std::to_string(r.index) + "/";
    files.push_back({rd + "run.csv", r.run_csv});
    files.push_back({rd + "summary.json", r.run_summary});
  }
  files.push_back({"campaign.csv", csv});
  files.push_back({"summary.json", sum});
  write_output_folder(dir, campaign_output_kind(), force, files);
}

}  // namespace hoclbf::io
