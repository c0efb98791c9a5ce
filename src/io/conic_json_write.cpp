// Writing conic problem files and solver results (docs/conic-json.md).
#include <cmath>
#include <stdexcept>
#include <string>

#include "conic_json_detail.hpp"
#include "hoclbf/io/atomic_file.hpp"
#include "hoclbf/io/conic_json.hpp"

namespace hoclbf::io {
namespace {

using namespace conic_json_detail;
using conic::Backend;
using conic::Cone;
using conic::SparseMatrix;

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
  try {
    write_file_atomically(path, text);
  } catch (const std::runtime_error& e) {
    throw ConicFileError(e.what());  // already "<path>: what failed: why"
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
