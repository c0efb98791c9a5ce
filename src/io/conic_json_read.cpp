// Reading and validating conic problem files (docs/conic-json.md).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>

#include "conic_json_detail.hpp"
#include "hoclbf/io/conic_json.hpp"
#include "hoclbf/io/input_file.hpp"

namespace hoclbf::io {
namespace {

using namespace conic_json_detail;
using conic::Backend;
using conic::Cone;
using conic::ConeType;
using conic::SparseMatrix;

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

// Where a field of the (syntactically valid) document starts: a walk over the text that
// follows the dotted path of every value ("A.vals[3]", "cones[1].dim", "settings.max_iter").
// Run only for a message, so a large file costs nothing until it is wrong. It also finds the
// first key that appears twice in one object (nlohmann keeps the last one without a word).
class JsonLocator {
 public:
  explicit JsonLocator(std::string_view text) : t_(text) {}

  /// Line of `field` (of its key for an object member); when the field does not exist, the
  /// line of its nearest existing parent; 1 for the document itself.
  int line_of(const std::string& field) {
    target_ = field;
    best_ = 1;
    find_duplicates_ = false;
    walk();
    return best_;
  }

  /// The first repeated key: its path and line; an empty path when there is none.
  std::pair<std::string, int> first_duplicate() {
    target_.clear();
    find_duplicates_ = true;
    walk();
    return {dup_path_, dup_line_};
  }

 private:
  void walk() {
    i_ = 0;
    line_ = 1;
    done_ = false;
    dup_path_.clear();
    dup_line_ = 0;
    std::string path;
    value(path, 1, 0);
  }

  void skip_space() {
    while (i_ < t_.size() &&
           (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r')) {
      if (t_[i_] == '\n') ++line_;
      ++i_;
    }
  }

  std::string string_token() {
    std::string out;
    ++i_;  // opening quote
    while (i_ < t_.size() && t_[i_] != '"') {
      if (t_[i_] == '\\' && i_ + 1 < t_.size()) out += t_[i_++];
      out += t_[i_++];
    }
    ++i_;  // closing quote
    return out;
  }

  // Records `path` (starting at `line`) against the target; true once the target is found.
  void visit(const std::string& path, int line) {
    if (target_.empty() || done_) return;
    if (path == target_) {
      best_ = line;
      done_ = true;
    } else if (path.empty() ||
               (target_.size() > path.size() && target_.compare(0, path.size(), path) == 0 &&
                (target_[path.size()] == '.' || target_[path.size()] == '['))) {
      best_ = line;
    }
  }

  void value(const std::string& path, int key_line, int depth) {
    skip_space();
    if (done_ || i_ >= t_.size() || depth > 256) return;
    visit(path, key_line);
    const char c = t_[i_];
    if (c == '{') {
      ++i_;
      std::set<std::string> keys;
      while (!done_) {
        skip_space();
        if (i_ >= t_.size() || t_[i_] == '}') break;
        if (t_[i_] == ',') {
          ++i_;
          continue;
        }
        const int kline = line_;
        const std::string key = string_token();
        const std::string child = path.empty() ? key : path + "." + key;
        if (find_duplicates_ && dup_path_.empty() && !keys.insert(key).second) {
          dup_path_ = child;
          dup_line_ = kline;
          done_ = true;
          return;
        }
        skip_space();
        if (i_ < t_.size() && t_[i_] == ':') ++i_;
        value(child, kline, depth + 1);
      }
      ++i_;
    } else if (c == '[') {
      ++i_;
      std::size_t index = 0;
      while (!done_) {
        skip_space();
        if (i_ >= t_.size() || t_[i_] == ']') break;
        if (t_[i_] == ',') {
          ++i_;
          continue;
        }
        value(path + "[" + std::to_string(index++) + "]", line_, depth + 1);
      }
      ++i_;
    } else if (c == '"') {
      string_token();
    } else {
      while (i_ < t_.size() &&
             std::string_view(",]} \t\r\n").find(t_[i_]) == std::string_view::npos)
        ++i_;
    }
  }

  std::string_view t_;
  std::size_t i_ = 0;
  int line_ = 1;
  std::string target_;
  int best_ = 1;
  bool done_ = false;
  bool find_duplicates_ = false;
  std::string dup_path_;
  int dup_line_ = 0;
};

// Every message is "<file>:<line>: <field>: <message>", the line that of the field in the text.
class Reader {
 public:
  Reader(std::string_view source, std::string_view text) : source_(source), text_(text) {}

  [[noreturn]] void fail(const std::string& field, const std::string& message) const {
    const std::string name = field.empty() ? "(document)" : field;
    const int line = JsonLocator(text_).line_of(field);
    throw ConicFileError(source_ + ":" + std::to_string(line) + ": " + name + ": " + message);
  }

  void require_object(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_object()) fail(field, "must be an object, got " + describe(v));
  }

  void require_array(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_array()) fail(field, "must be an array, got " + describe(v));
  }

  const nlohmann::json& member(const nlohmann::json& object, std::string_view key,
                               const std::string& where) const {
    auto it = object.find(key);
    if (it == object.end())
      fail((where.empty() ? "" : where + ".") + std::string(key), "is required (a missing field)");
    return *it;
  }

  void reject_unknown_keys(const nlohmann::json& object,
                           std::initializer_list<std::string_view> keys,
                           const std::string& where) const {
    for (const auto& [key, value] : object.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string known;
        for (std::string_view k : keys) known += (known.empty() ? "" : ", ") + std::string(k);
        fail((where.empty() ? "" : where + ".") + key,
             "is not a known field (known: " + known + ")");
      }
    }
  }

  /// A finite double. JSON has no NaN or infinity: writers emit null or strings for them,
  /// and an overflowing literal (1e400) parses as infinity; each is named for what it is.
  double finite_number(const nlohmann::json& v, const std::string& field) const {
    if (v.is_number()) {
      const double d = v.get<double>();
      if (std::isnan(d)) fail(field, "is NaN");
      if (std::isinf(d)) fail(field, "is infinite (" + v.dump() + " overflows a double)");
      return d;
    }
    if (v.is_null()) {
      fail(field,
           "is null; only finite numbers are allowed (JSON writers emit null for NaN "
           "and infinities)");
    }
    if (v.is_string()) {
      const std::string s = lowercase(v.get<std::string>());
      if (s == "nan" || s == "+nan" || s == "-nan") {
        fail(field,
             "is NaN (written \"" + v.get<std::string>() + "\"); only finite numbers are allowed");
      }
      if (s == "inf" || s == "+inf" || s == "-inf" || s == "infinity" || s == "+infinity" ||
          s == "-infinity") {
        fail(field, "is infinite (written \"" + v.get<std::string>() +
                        "\"); only finite numbers are allowed");
      }
    }
    fail(field, "must be a number, got " + describe(v));
  }

  long long integer(const nlohmann::json& v, const std::string& field) const {
    if (v.is_number_unsigned()) {
      const auto u = v.get<unsigned long long>();
      if (u > static_cast<unsigned long long>(std::numeric_limits<int>::max())) {
        fail(field, "= " + v.dump() + " is too large");
      }
      return static_cast<long long>(u);
    }
    if (v.is_number_integer()) return v.get<long long>();
    fail(field, "must be an integer, got " + describe(v));
  }

  int integer_at_least(const nlohmann::json& v, const std::string& field, int min_value) const {
    const long long i = integer(v, field);
    if (i < min_value) {
      fail(field, "must be ≥ " + std::to_string(min_value) + ", got " + std::to_string(i));
    }
    if (i > std::numeric_limits<int>::max())
      fail(field, "= " + std::to_string(i) + " is too large");
    return static_cast<int>(i);
  }

  Eigen::VectorXd vector(const nlohmann::json& v, const std::string& field, Eigen::Index expected,
                         const std::string& expected_name) const {
    require_array(v, field);
    if (static_cast<Eigen::Index>(v.size()) != expected) {
      fail(field, "has " + std::to_string(v.size()) + " entries, expected " + expected_name +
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
      fail(field + ".cols", "has " + std::to_string(c.size()) + " entries but " + field +
                                ".rows has " + std::to_string(r.size()));
    }
    if (x.size() != r.size()) {
      fail(field + ".vals", "has " + std::to_string(x.size()) + " entries but " + field +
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
        fail(rf, "= " + std::to_string(i) + " is out of range [0, " + std::to_string(rows) + ") (" +
                     rows_name + " = " + std::to_string(rows) + ")");
      }
      if (j < 0 || j >= cols) {
        fail(cf, "= " + std::to_string(j) + " is out of range [0, " + std::to_string(cols) + ") (" +
                     cols_name + " = " + std::to_string(cols) + ")");
      }
      if (upper_triangle && i > j) {
        fail(indexed(field + ".rows", k),
             "entry " + std::to_string(k) + " of " + field + " at (" + std::to_string(i) + ", " +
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
        fail(indexed(field + ".rows", order[k]),
             "lists entry (" + std::to_string(p.row()) + ", " + std::to_string(p.col()) +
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
  std::string_view text_;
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
    if (!t.is_string()) rd.fail(field + ".type", "must be a string, got " + describe(t));
    const std::string type = t.get<std::string>();
    ConeType ct;
    if (type == "zero") {
      ct = ConeType::Zero;
    } else if (type == "nonnegative") {
      ct = ConeType::Nonnegative;
    } else if (type == "soc") {
      ct = ConeType::SecondOrder;
    } else {
      rd.fail(field + ".type",
              "must be \"zero\", \"nonnegative\" or \"soc\", got \"" + type + "\"");
    }
    const int dim = rd.integer_at_least(rd.member(v[k], "dim", field), field + ".dim", 1);
    total += dim;
    cones.push_back({ct, dim});
  }
  if (total != m) {
    rd.fail("cones", "dimensions add up to " + std::to_string(total) +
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
  rd.fail(field, "must be \"automatic\", \"dense\" or \"sparse\", got " + describe(v));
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
        if (!value.is_boolean()) rd.fail(field, "must be true or false, got " + describe(value));
        settings.*s.member = value.get<bool>();
        known = true;
      }
    }
    if (!known) rd.fail(field, "is not a known field (see docs/conic-json.md)");
  }
}

ConicReference read_reference(const Reader& rd, const nlohmann::json& v, int n, int m) {
  rd.require_object(v, "reference");
  rd.reject_unknown_keys(v, {"solver", "objective", "x", "s", "z"}, "reference");
  ConicReference ref;
  if (auto it = v.find("solver"); it != v.end()) {
    if (!it->is_string()) rd.fail("reference.solver", "must be a string, got " + describe(*it));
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
  if (!it->is_string()) rd.fail(std::string(key), "must be a string, got " + describe(*it));
  return it->get<std::string>();
}

}  // namespace

ConicProblemFile parse_conic_problem(std::string_view text, std::string_view source) {
  const Reader rd(source, text);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    // A parse error knows its byte; a literal such as 1e400 overflows a double and nlohmann
    // reports it as out_of_range.406 (no byte): the number's text is in the message.
    std::size_t byte = text.size();
    if (const auto* pe = dynamic_cast<const nlohmann::json::parse_error*>(&e)) {
      byte = std::min(text.size(), pe->byte > 0 ? pe->byte - 1 : 0);
    } else if (const std::string what = e.what(); what.find('\'') != std::string::npos) {
      // "number overflow parsing '1e400'": the first such literal outside a string.
      const std::size_t open = what.find('\'');
      const std::string literal = what.substr(open + 1, what.find('\'', open + 1) - open - 1);
      for (std::size_t at = text.find(literal); at != std::string_view::npos;
           at = text.find(literal, at + 1)) {
        const char before = at > 0 ? text[at - 1] : ' ';
        if (before != '"' && (before == ' ' || before == '[' || before == ',' || before == ':' ||
                              before == '\n' || before == '\t')) {
          byte = at;
          break;
        }
      }
    }
    const auto line =
        1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(byte), '\n');
    const auto last_newline = text.rfind('\n', byte == 0 ? 0 : byte - 1);
    const std::size_t column =
        last_newline == std::string_view::npos || byte == 0 ? byte + 1 : byte - last_newline;
    const bool overflow = dynamic_cast<const nlohmann::json::parse_error*>(&e) == nullptr;
    throw ConicFileError(
        std::string(source) + ":" + std::to_string(line) + ":" + std::to_string(column) +
        ": JSON syntax error: " + (overflow ? "numbers must be finite doubles: " : "") + e.what());
  }
  // nlohmann keeps the last of two equal keys without a word; a file that gives "q" twice
  // is ambiguous, so repeats are refused.
  if (const auto [dup, line] = JsonLocator(text).first_duplicate(); !dup.empty())
    throw ConicFileError(std::string(source) + ":" + std::to_string(line) + ": " + dup +
                         ": appears twice in one object");

  rd.require_object(root, "");
  rd.reject_unknown_keys(root,
                         {"format", "name", "description", "n", "m", "P", "q", "A", "b", "cones",
                          "settings", "reference"},
                         "");
  if (auto it = root.find("format"); it != root.end()) {
    if (!it->is_string() || it->get<std::string>() != kFormat) {
      rd.fail("format", "must be \"" + std::string(kFormat) + "\", got " + describe(*it));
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
  std::string text;
  try {
    text = read_input_file(path, "problem", kMaxProblemFileBytes);
  } catch (const InputFileError& e) {
    throw ConicFileError(e.what());
  }
  return parse_conic_problem(text, source);
}

}  // namespace hoclbf::io
