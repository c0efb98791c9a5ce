// Reader and writer of conic problem files (docs/conic-json.md).
#include "hoclbf/io/conic_json.hpp"

#include <unistd.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>

namespace hoclbf::io {
namespace {

using conic::Backend;
using conic::Cone;
using conic::ConeType;
using conic::Settings;
using conic::SparseMatrix;

constexpr std::string_view kFormat = "hoclbf.conic/1";

// Every Settings member a file may override, by the key used in files. Keeping one table
// for reading and writing means the two can never disagree about a name.
struct DoubleSetting {
  const char* key;
  double Settings::*member;
};
struct IntSetting {
  const char* key;
  int Settings::*member;
  int min_value;
};
struct BoolSetting {
  const char* key;
  bool Settings::*member;
};

constexpr std::array kDoubleSettings{
    DoubleSetting{"time_limit_s", &Settings::time_limit_s},
    DoubleSetting{"tol_gap_abs", &Settings::tol_gap_abs},
    DoubleSetting{"tol_gap_rel", &Settings::tol_gap_rel},
    DoubleSetting{"tol_feas", &Settings::tol_feas},
    DoubleSetting{"tol_infeas_abs", &Settings::tol_infeas_abs},
    DoubleSetting{"tol_infeas_rel", &Settings::tol_infeas_rel},
    DoubleSetting{"tol_ktratio", &Settings::tol_ktratio},
    DoubleSetting{"reduced_tol_gap_abs", &Settings::reduced_tol_gap_abs},
    DoubleSetting{"reduced_tol_gap_rel", &Settings::reduced_tol_gap_rel},
    DoubleSetting{"reduced_tol_feas", &Settings::reduced_tol_feas},
    DoubleSetting{"reduced_tol_infeas_abs", &Settings::reduced_tol_infeas_abs},
    DoubleSetting{"reduced_tol_infeas_rel", &Settings::reduced_tol_infeas_rel},
    DoubleSetting{"reduced_tol_ktratio", &Settings::reduced_tol_ktratio},
    DoubleSetting{"max_step_fraction", &Settings::max_step_fraction},
    DoubleSetting{"min_terminate_step_length", &Settings::min_terminate_step_length},
    DoubleSetting{"equilibrate_min_scaling", &Settings::equilibrate_min_scaling},
    DoubleSetting{"equilibrate_max_scaling", &Settings::equilibrate_max_scaling},
    DoubleSetting{"static_regularization_constant", &Settings::static_regularization_constant},
    DoubleSetting{"static_regularization_proportional",
                  &Settings::static_regularization_proportional},
    DoubleSetting{"dynamic_regularization_eps", &Settings::dynamic_regularization_eps},
    DoubleSetting{"dynamic_regularization_delta", &Settings::dynamic_regularization_delta},
    DoubleSetting{"iterative_refinement_reltol", &Settings::iterative_refinement_reltol},
    DoubleSetting{"iterative_refinement_abstol", &Settings::iterative_refinement_abstol},
    DoubleSetting{"iterative_refinement_stop_ratio", &Settings::iterative_refinement_stop_ratio},
    DoubleSetting{"iterative_refinement_mu_fraction", &Settings::iterative_refinement_mu_fraction},
    DoubleSetting{"equilibrate_tolerance", &Settings::equilibrate_tolerance},
};
constexpr std::array kIntSettings{
    IntSetting{"max_iter", &Settings::max_iter, 0},
    IntSetting{"verbose", &Settings::verbose, 0},
    IntSetting{"equilibrate_max_iter", &Settings::equilibrate_max_iter, 0},
    IntSetting{"iterative_refinement_max_iter", &Settings::iterative_refinement_max_iter, 0},
    IntSetting{"dense_max_size", &Settings::dense_max_size, 0},
};
constexpr std::array kBoolSettings{
    BoolSetting{"equilibrate", &Settings::equilibrate},
    BoolSetting{"static_regularization", &Settings::static_regularization},
    BoolSetting{"dynamic_regularization", &Settings::dynamic_regularization},
    BoolSetting{"iterative_refinement", &Settings::iterative_refinement},
};

std::string_view cone_type_name(ConeType type) {
  switch (type) {
    case ConeType::Zero:
      return "zero";
    case ConeType::Nonnegative:
      return "nonnegative";
    case ConeType::SecondOrder:
      return "soc";
  }
  return "?";
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// A short rendering of a JSON value for error messages: the value itself when it is small,
/// its type otherwise.
std::string describe(const nlohmann::json& v) {
  if (v.is_array()) return "an array of " + std::to_string(v.size());
  if (v.is_object()) return "an object";
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  if (v.is_string()) return "string " + text;
  return text;
}

std::string indexed(std::string_view field, std::size_t i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

// Collects the file name once so every message starts with it.
class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw ConicFileError(source_ + ": " + message);
  }

  void require_object(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_object()) fail(field + " must be an object, got " + describe(v));
  }

  void require_array(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_array()) fail(field + " must be an array, got " + describe(v));
  }

  const nlohmann::json& member(const nlohmann::json& object, std::string_view key,
                               const std::string& where) const {
    auto it = object.find(key);
    if (it == object.end()) {
      fail("missing field \"" + (where.empty() ? "" : where + ".") + std::string(key) + "\"");
    }
    return *it;
  }

  void reject_unknown_keys(const nlohmann::json& object,
                           std::initializer_list<std::string_view> keys,
                           const std::string& where) const {
    for (const auto& [key, value] : object.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string known;
        for (std::string_view k : keys) known += (known.empty() ? "" : ", ") + std::string(k);
        fail("unknown field \"" + (where.empty() ? "" : where + ".") + key + "\" (known: " + known +
             ")");
      }
    }
  }

  /// A finite double. JSON has no NaN or infinity: writers emit null or strings for them,
  /// and an overflowing literal (1e400) parses as infinity; each is named for what it is.
  double finite_number(const nlohmann::json& v, const std::string& field) const {
    if (v.is_number()) {
      const double d = v.get<double>();
      if (std::isnan(d)) fail(field + " is NaN");
      if (std::isinf(d)) fail(field + " is infinite (" + v.dump() + " overflows a double)");
      return d;
    }
    if (v.is_null()) {
      fail(field +
           " is null; only finite numbers are allowed (JSON writers emit null for NaN "
           "and infinities)");
    }
    if (v.is_string()) {
      const std::string s = lowercase(v.get<std::string>());
      if (s == "nan" || s == "+nan" || s == "-nan") {
        fail(field + " is NaN (written \"" + v.get<std::string>() +
             "\"); only finite numbers are allowed");
      }
      if (s == "inf" || s == "+inf" || s == "-inf" || s == "infinity" || s == "+infinity" ||
          s == "-infinity") {
        fail(field + " is infinite (written \"" + v.get<std::string>() +
             "\"); only finite numbers are allowed");
      }
    }
    fail(field + " must be a number, got " + describe(v));
  }

  long long integer(const nlohmann::json& v, const std::string& field) const {
    if (v.is_number_unsigned()) {
      const auto u = v.get<unsigned long long>();
      if (u > static_cast<unsigned long long>(std::numeric_limits<int>::max())) {
        fail(field + " = " + v.dump() + " is too large");
      }
      return static_cast<long long>(u);
    }
    if (v.is_number_integer()) return v.get<long long>();
    fail(field + " must be an integer, got " + describe(v));
  }

  int integer_at_least(const nlohmann::json& v, const std::string& field, int min_value) const {
    const long long i = integer(v, field);
    if (i < min_value) {
      fail(field + " must be ≥ " + std::to_string(min_value) + ", got " + std::to_string(i));
    }
    if (i > std::numeric_limits<int>::max())
      fail(field + " = " + std::to_string(i) + " is too large");
    return static_cast<int>(i);
  }

  Eigen::VectorXd vector(const nlohmann::json& v, const std::string& field, Eigen::Index expected,
                         const std::string& expected_name) const {
    require_array(v, field);
    if (static_cast<Eigen::Index>(v.size()) != expected) {
      fail(field + " has " + std::to_string(v.size()) + " entries, expected " + expected_name +
           " = " + std::to_string(expected));
    }
    Eigen::VectorXd out(expected);
    for (std::size_t i = 0; i < v.size(); ++i) {
      out[static_cast<Eigen::Index>(i)] = finite_number(v[i], indexed(field, i));
    }
    return out;
  }

  /// Triplets {"rows": [...], "cols": [...], "vals": [...]}, zero-based. The stored pattern
  /// keeps explicit zeros, because the pattern fixed at setup decides which entries
  /// update_P/update_A may change later.
  SparseMatrix matrix(const nlohmann::json& v, const std::string& field, int rows,
                      const std::string& rows_name, int cols, const std::string& cols_name,
                      bool upper_triangle) const {
    require_object(v, field);
    reject_unknown_keys(v, {"rows", "cols", "vals"}, field);
    const auto& r = member(v, "rows", field);
    const auto& c = member(v, "cols", field);
    const auto& x = member(v, "vals", field);
    require_array(r, field + ".rows");
    require_array(c, field + ".cols");
    require_array(x, field + ".vals");
    if (c.size() != r.size()) {
      fail(field + ".cols has " + std::to_string(c.size()) + " entries but " + field +
           ".rows has " + std::to_string(r.size()));
    }
    if (x.size() != r.size()) {
      fail(field + ".vals has " + std::to_string(x.size()) + " entries but " + field +
           ".rows has " + std::to_string(r.size()));
    }
    std::vector<Eigen::Triplet<double, int>> triplets;
    triplets.reserve(r.size());
    for (std::size_t k = 0; k < r.size(); ++k) {
      const std::string rf = indexed(field + ".rows", k);
      const std::string cf = indexed(field + ".cols", k);
      const long long i = integer(r[k], rf);
      const long long j = integer(c[k], cf);
      if (i < 0 || i >= rows) {
        fail(rf + " = " + std::to_string(i) + " is out of range [0, " + std::to_string(rows) +
             ") (" + rows_name + " = " + std::to_string(rows) + ")");
      }
      if (j < 0 || j >= cols) {
        fail(cf + " = " + std::to_string(j) + " is out of range [0, " + std::to_string(cols) +
             ") (" + cols_name + " = " + std::to_string(cols) + ")");
      }
      if (upper_triangle && i > j) {
        fail(field + " entry " + std::to_string(k) + " at (" + std::to_string(i) + ", " +
             std::to_string(j) + ") is below the diagonal; give the upper triangle only");
      }
      const double value = finite_number(x[k], indexed(field + ".vals", k));
      triplets.emplace_back(static_cast<int>(i), static_cast<int>(j), value);
    }
    // setFromTriplets would silently add duplicates; a file that lists an entry twice is
    // more likely a mistake than an intended sum.
    std::vector<std::size_t> order(triplets.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::tie(triplets[a].col(), triplets[a].row(), a) <
             std::tie(triplets[b].col(), triplets[b].row(), b);
    });
    for (std::size_t k = 1; k < order.size(); ++k) {
      const auto& p = triplets[order[k - 1]];
      const auto& q = triplets[order[k]];
      if (p.row() == q.row() && p.col() == q.col()) {
        fail(field + " lists entry (" + std::to_string(p.row()) + ", " + std::to_string(p.col()) +
             ") twice: " + indexed(field + ".vals", order[k - 1]) + " and " +
             indexed(field + ".vals", order[k]));
      }
    }
    SparseMatrix out(rows, cols);
    out.setFromTriplets(triplets.begin(), triplets.end());
    out.makeCompressed();
    return out;
  }

 private:
  std::string source_;
};

std::vector<Cone> read_cones(const Reader& rd, const nlohmann::json& v, int m) {
  rd.require_array(v, "cones");
  std::vector<Cone> cones;
  long long total = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string field = indexed("cones", k);
    rd.require_object(v[k], field);
    rd.reject_unknown_keys(v[k], {"type", "dim"}, field);
    const auto& t = rd.member(v[k], "type", field);
    if (!t.is_string()) rd.fail(field + ".type must be a string, got " + describe(t));
    const std::string type = t.get<std::string>();
    ConeType ct;
    if (type == "zero") {
      ct = ConeType::Zero;
    } else if (type == "nonnegative") {
      ct = ConeType::Nonnegative;
    } else if (type == "soc") {
      ct = ConeType::SecondOrder;
    } else {
      rd.fail(field + ".type must be \"zero\", \"nonnegative\" or \"soc\", got \"" + type + "\"");
    }
    const int dim = rd.integer_at_least(rd.member(v[k], "dim", field), field + ".dim", 1);
    total += dim;
    cones.push_back({ct, dim});
  }
  if (total != m) {
    rd.fail("cones dimensions add up to " + std::to_string(total) +
            ", expected m = " + std::to_string(m));
  }
  return cones;
}

Backend parse_backend(const Reader& rd, const nlohmann::json& v, const std::string& field) {
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "automatic") return Backend::Automatic;
    if (s == "dense") return Backend::Dense;
    if (s == "sparse") return Backend::Sparse;
  }
  rd.fail(field + " must be \"automatic\", \"dense\" or \"sparse\", got " + describe(v));
}

void read_settings(const Reader& rd, const nlohmann::json& v, Settings& settings) {
  rd.require_object(v, "settings");
  for (const auto& [key, value] : v.items()) {
    const std::string field = "settings." + key;
    if (key == "backend") {
      settings.backend = parse_backend(rd, value, field);
      continue;
    }
    bool known = false;
    for (const auto& s : kDoubleSettings) {
      if (key == s.key) {
        settings.*s.member = rd.finite_number(value, field);
        known = true;
      }
    }
    for (const auto& s : kIntSettings) {
      if (key == s.key) {
        settings.*s.member = rd.integer_at_least(value, field, s.min_value);
        known = true;
      }
    }
    for (const auto& s : kBoolSettings) {
      if (key == s.key) {
        if (!value.is_boolean()) rd.fail(field + " must be true or false, got " + describe(value));
        settings.*s.member = value.get<bool>();
        known = true;
      }
    }
    if (!known) rd.fail("unknown field \"" + field + "\" (see docs/conic-json.md)");
  }
}

ConicReference read_reference(const Reader& rd, const nlohmann::json& v, int n, int m) {
  rd.require_object(v, "reference");
  rd.reject_unknown_keys(v, {"solver", "objective", "x", "s", "z"}, "reference");
  ConicReference ref;
  if (auto it = v.find("solver"); it != v.end()) {
    if (!it->is_string()) rd.fail("reference.solver must be a string, got " + describe(*it));
    ref.solver = it->get<std::string>();
  }
  ref.objective = rd.finite_number(rd.member(v, "objective", "reference"), "reference.objective");
  ref.x = rd.vector(rd.member(v, "x", "reference"), "reference.x", n, "n");
  if (auto it = v.find("s"); it != v.end()) ref.s = rd.vector(*it, "reference.s", m, "m");
  if (auto it = v.find("z"); it != v.end()) ref.z = rd.vector(*it, "reference.z", m, "m");
  return ref;
}

std::string optional_string(const Reader& rd, const nlohmann::json& root, std::string_view key) {
  auto it = root.find(key);
  if (it == root.end()) return {};
  if (!it->is_string()) rd.fail(std::string(key) + " must be a string, got " + describe(*it));
  return it->get<std::string>();
}

// ---- writing ----------------------------------------------------------------------------

class Writer {
 public:
  explicit Writer(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw ConicFileError(source_ + ": " + message);
  }

  double finite(double v, const std::string& field) const {
    if (std::isnan(v)) fail("cannot write " + field + ": it is NaN");
    if (std::isinf(v)) fail("cannot write " + field + ": it is infinite");
    return v;
  }

  Json vector(const Eigen::VectorXd& v, const std::string& field) const {
    Json out = Json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      out.push_back(finite(v[i], indexed(field, static_cast<std::size_t>(i))));
    }
    return out;
  }

  /// Triplets in CSC order (column by column, rows ascending), every stored entry including
  /// explicit zeros, so that reading the file back gives the same pattern.
  Json matrix(const SparseMatrix& M, const std::string& field, bool upper_triangle) const {
    Json rows = Json::array(), cols = Json::array(), vals = Json::array();
    std::size_t k = 0;
    for (int j = 0; j < M.outerSize(); ++j) {
      for (SparseMatrix::InnerIterator it(M, j); it; ++it, ++k) {
        if (upper_triangle && it.row() > it.col()) {
          fail("cannot write " + field + ": entry (" + std::to_string(it.row()) + ", " +
               std::to_string(it.col()) + ") is below the diagonal; P holds the upper triangle");
        }
        rows.push_back(it.row());
        cols.push_back(it.col());
        vals.push_back(finite(it.value(), indexed(field + ".vals", k)));
      }
    }
    Json out = Json::object();
    out["rows"] = std::move(rows);
    out["cols"] = std::move(cols);
    out["vals"] = std::move(vals);
    return out;
  }

 private:
  std::string source_;
};

Json settings_overrides(const Writer& wr, const Settings& s) {
  const Settings defaults;
  Json out = Json::object();
  if (s.backend != defaults.backend) out["backend"] = std::string(backend_name(s.backend));
  for (const auto& d : kDoubleSettings) {
    const double v = s.*d.member;
    // Compare bit patterns' meaning, not just values, so NaN is caught rather than skipped.
    if (!(v == defaults.*d.member)) out[d.key] = wr.finite(v, std::string("settings.") + d.key);
  }
  for (const auto& d : kIntSettings) {
    if (s.*d.member != defaults.*d.member) out[d.key] = s.*d.member;
  }
  for (const auto& d : kBoolSettings) {
    if (s.*d.member != defaults.*d.member) out[d.key] = s.*d.member;
  }
  return out;
}

/// Top level and its object members one key per line, arrays on one line: readable in an
/// editor and in diffs without spreading a 2,000-entry vector over 2,000 lines.
void pretty(std::string& out, const Json& v, int depth) {
  if (v.is_object() && depth < 2 && !v.empty()) {
    const std::string indent(static_cast<std::size_t>(2 * (depth + 1)), ' ');
    out += "{\n";
    bool first = true;
    for (const auto& [key, value] : v.items()) {
      if (!first) out += ",\n";
      first = false;
      out += indent;
      out += Json(key).dump();
      out += ": ";
      pretty(out, value, depth + 1);
    }
    out += "\n";
    out += std::string(static_cast<std::size_t>(2 * depth), ' ');
    out += "}";
    return;
  }
  out += v.dump();
}

Json finite_or_null(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

Json vector_or_nulls(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(finite_or_null(v[i]));
  return out;
}

}  // namespace

std::string_view backend_name(Backend backend) {
  switch (backend) {
    case Backend::Automatic:
      return "automatic";
    case Backend::Dense:
      return "dense";
    case Backend::Sparse:
      return "sparse";
  }
  return "?";
}

ConicProblemFile parse_conic_problem(std::string_view text, std::string_view source) {
  const Reader rd(source);

  // nlohmann keeps the last of two equal keys without a word; a file that gives "q" twice
  // is ambiguous, so track the keys of every open object and refuse repeats.
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  const nlohmann::json::parser_callback_t callback =
      [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
        using E = nlohmann::json::parse_event_t;
        if (event == E::object_start) open_objects.emplace_back();
        if (event == E::object_end && !open_objects.empty()) open_objects.pop_back();
        if (event == E::key && !open_objects.empty() && duplicate.empty()) {
          const std::string key = parsed.get<std::string>();
          if (!open_objects.back().insert(key).second) duplicate = key;
        }
        return true;
      };
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text.begin(), text.end(), callback);
  } catch (const nlohmann::json::parse_error& e) {
    rd.fail(std::string("malformed JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    // A literal such as 1e400 overflows a double: nlohmann reports it as out_of_range.406.
    rd.fail(std::string("malformed JSON (numbers must be finite doubles): ") + e.what());
  }
  if (!duplicate.empty()) rd.fail("field \"" + duplicate + "\" appears twice in one object");

  rd.require_object(root, "the top level");
  rd.reject_unknown_keys(root,
                         {"format", "name", "description", "n", "m", "P", "q", "A", "b", "cones",
                          "settings", "reference"},
                         "");
  if (auto it = root.find("format"); it != root.end()) {
    if (!it->is_string() || it->get<std::string>() != kFormat) {
      rd.fail("format must be \"" + std::string(kFormat) + "\", got " + describe(*it));
    }
  }

  ConicProblemFile file;
  file.name = optional_string(rd, root, "name");
  file.description = optional_string(rd, root, "description");
  const int n = rd.integer_at_least(rd.member(root, "n", ""), "n", 1);
  const int m = rd.integer_at_least(rd.member(root, "m", ""), "m", 0);

  auto& prob = file.problem;
  prob.q = rd.vector(rd.member(root, "q", ""), "q", n, "n");
  prob.b = rd.vector(rd.member(root, "b", ""), "b", m, "m");
  // A missing P means a linear objective.
  if (auto it = root.find("P"); it != root.end()) {
    prob.P = rd.matrix(*it, "P", n, "n", n, "n", /*upper_triangle=*/true);
  } else {
    prob.P = SparseMatrix(n, n);
    prob.P.makeCompressed();
  }
  prob.A = rd.matrix(rd.member(root, "A", ""), "A", m, "m", n, "n", /*upper_triangle=*/false);
  prob.cones = read_cones(rd, rd.member(root, "cones", ""), m);
  if (auto it = root.find("settings"); it != root.end()) read_settings(rd, *it, file.settings);
  if (auto it = root.find("reference"); it != root.end()) {
    file.reference = read_reference(rd, *it, n, m);
  }
  return file;
}

ConicProblemFile read_conic_problem(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConicFileError(source + ": cannot open file (" + std::strerror(errno) + ")");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConicFileError(source + ": read error");
  return parse_conic_problem(buffer.str(), source);
}

std::string format_json(const Json& value) {
  std::string out;
  pretty(out, value, 0);
  out += "\n";
  return out;
}

std::string format_conic_problem(const ConicProblemFile& file, std::string_view source) {
  const Writer wr(source);
  const auto& prob = file.problem;
  const Eigen::Index n = prob.q.size();
  const Eigen::Index m = prob.b.size();
  if (n < 1) wr.fail("cannot write: q is empty (n must be ≥ 1)");
  if (prob.P.rows() != n || prob.P.cols() != n) {
    wr.fail("cannot write: P is " + std::to_string(prob.P.rows()) + "×" +
            std::to_string(prob.P.cols()) + ", expected n×n with n = " + std::to_string(n));
  }
  if (prob.A.rows() != m || prob.A.cols() != n) {
    wr.fail("cannot write: A is " + std::to_string(prob.A.rows()) + "×" +
            std::to_string(prob.A.cols()) + ", expected m×n = " + std::to_string(m) + "×" +
            std::to_string(n));
  }
  long long total = 0;
  Json cones = Json::array();
  for (std::size_t k = 0; k < prob.cones.size(); ++k) {
    const Cone& c = prob.cones[k];
    if (c.dim < 1) {
      wr.fail("cannot write: cones[" + std::to_string(k) + "].dim must be ≥ 1, got " +
              std::to_string(c.dim));
    }
    total += c.dim;
    Json cone = Json::object();
    cone["type"] = std::string(cone_type_name(c.type));
    cone["dim"] = c.dim;
    cones.push_back(std::move(cone));
  }
  if (total != m) {
    wr.fail("cannot write: cones dimensions add up to " + std::to_string(total) +
            ", expected m = " + std::to_string(m));
  }

  Json root = Json::object();
  root["format"] = std::string(kFormat);
  if (!file.name.empty()) root["name"] = file.name;
  if (!file.description.empty()) root["description"] = file.description;
  root["n"] = n;
  root["m"] = m;
  root["P"] = wr.matrix(prob.P, "P", /*upper_triangle=*/true);
  root["q"] = wr.vector(prob.q, "q");
  root["A"] = wr.matrix(prob.A, "A", /*upper_triangle=*/false);
  root["b"] = wr.vector(prob.b, "b");
  root["cones"] = std::move(cones);
  if (Json s = settings_overrides(wr, file.settings); !s.empty()) root["settings"] = std::move(s);
  if (file.reference) {
    const auto& ref = *file.reference;
    if (ref.x.size() != n) wr.fail("cannot write: reference.x must have n entries");
    if (ref.s.size() != 0 && ref.s.size() != m)
      wr.fail("cannot write: reference.s must have m entries");
    if (ref.z.size() != 0 && ref.z.size() != m)
      wr.fail("cannot write: reference.z must have m entries");
    Json r = Json::object();
    if (!ref.solver.empty()) r["solver"] = ref.solver;
    r["objective"] = wr.finite(ref.objective, "reference.objective");
    r["x"] = wr.vector(ref.x, "reference.x");
    if (ref.s.size() != 0) r["s"] = wr.vector(ref.s, "reference.s");
    if (ref.z.size() != 0) r["z"] = wr.vector(ref.z, "reference.z");
    root["reference"] = std::move(r);
  }
  return format_json(root);
}

void write_text_file_atomically(const std::filesystem::path& path, std::string_view text) {
  static std::atomic<unsigned> counter{0};
  const std::string source = path.string();
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw ConicFileError(source + ": cannot create " + tmp.string() + " (" +
                           std::strerror(errno) + ")");
    }
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw ConicFileError(source + ": write error");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw ConicFileError(source + ": cannot rename temporary file into place (" + ec.message() +
                         ")");
  }
}

void write_conic_problem(const std::filesystem::path& path, const ConicProblemFile& file) {
  // Format completely before touching the file system: a data error leaves nothing behind.
  write_text_file_atomically(path, format_conic_problem(file, path.string()));
}

void write_conic_problem(const std::filesystem::path& path, const conic::Problem& problem,
                         const conic::Settings& settings, std::string_view name) {
  ConicProblemFile file;
  file.name = std::string(name);
  file.problem = problem;
  file.settings = settings;
  write_conic_problem(path, file);
}

Json result_to_json(const conic::Result& result) {
  Json out = Json::object();
  out["status"] = std::string(conic::to_string(result.status));
  out["objective"] = finite_or_null(result.objective);
  out["dual_objective"] = finite_or_null(result.dual_objective);
  out["iterations"] = result.iterations;
  out["solve_time_s"] = finite_or_null(result.solve_time_s);
  out["primal_residual"] = finite_or_null(result.primal_residual);
  out["dual_residual"] = finite_or_null(result.dual_residual);
  out["gap"] = finite_or_null(result.gap);
  out["backend"] = std::string(backend_name(result.backend_used));
  out["message"] = std::string(result.message);
  out["x"] = vector_or_nulls(result.x);
  out["s"] = vector_or_nulls(result.s);
  out["z"] = vector_or_nulls(result.z);
  return out;
}

}  // namespace hoclbf::io
