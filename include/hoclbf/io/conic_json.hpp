// Conic problem files: a JSON format for hoclbf::conic problems (docs/conic-json.md), used by
// `hoclbf solve`, the CVXOPT reference suite and problem dumps.
//
//   auto file = hoclbf::io::read_conic_problem("lp.json");   // throws ConicFileError
//   hoclbf::conic::Solver solver;
//   solver.setup(file.problem, file.settings);
//   std::cout << hoclbf::io::result_to_json(solver.solve()).dump(2) << "\n";
//   hoclbf::io::write_conic_problem("copy.json", file.problem, file.settings, "lp");
//
// Reading validates everything the file can get wrong (types, finiteness, index ranges,
// dimensions, cone sizes) and throws ConicFileError whose message names the file, the line, the
// field with its index and the offending value, e.g. `lp.json:9: A.vals[12]: is NaN (written
// "nan")`; a file is read whole up to io::kMaxProblemFileBytes (input_file.hpp). Writers write to
// a temporary file next to the target and rename it, so an error never leaves a half-written
// file behind. Doubles are written in the shortest form that reads back bit-for-bit.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::io {

/// Key order is kept as written, so files and results read in a fixed, logical order.
using Json = nlohmann::ordered_json;

/// Any defect of a conic problem file or an I/O failure; what() starts with "<file>:" (then
/// "<line>: <field>: " for a defect of the content).
class ConicFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The optional "reference" block: a solution computed by another solver (CVXOPT in the
/// reference suite), kept next to the problem so a test can compare against it.
struct ConicReference {
  std::string solver;  ///< e.g. "cvxopt 1.3.0 coneqp"
  double objective = 0.0;
  Eigen::VectorXd x;  ///< n entries
  Eigen::VectorXd s;  ///< m entries, or empty when the file has none
  Eigen::VectorXd z;  ///< m entries, or empty when the file has none
};

/// Everything a conic problem file holds.
struct ConicProblemFile {
  std::string name;         ///< optional "name"; empty when absent
  std::string description;  ///< optional free text
  conic::Problem problem;
  conic::Settings settings;  ///< defaults, with the file's "settings" overrides applied
  std::optional<ConicReference> reference;
};

/// Reads and validates a conic problem file. Throws ConicFileError.
ConicProblemFile read_conic_problem(const std::filesystem::path& path);

/// Parses file contents; `source` names the file in error messages.
ConicProblemFile parse_conic_problem(std::string_view text, std::string_view source);

/// The file's JSON text. Only settings that differ from the defaults are written. Throws
/// ConicFileError (naming `source`) when the data could not be read back: NaN/Inf, entries
/// below P's diagonal, dimensions that disagree.
std::string format_conic_problem(const ConicProblemFile& file, std::string_view source);

/// Writes a conic problem file atomically (temporary file + rename). Throws ConicFileError.
void write_conic_problem(const std::filesystem::path& path, const ConicProblemFile& file);
void write_conic_problem(const std::filesystem::path& path, const conic::Problem& problem,
                         const conic::Settings& settings = {}, std::string_view name = {});

/// Result as JSON: status string, objective, dual objective, iterations, solve time,
/// residuals, gap, backend, message, x, s, z. NaN and infinite numbers become null.
Json result_to_json(const conic::Result& result);

/// JSON text laid out like the problem files: the top level and its object members one key
/// per line, arrays on one line; ends with a newline.
std::string format_json(const Json& value);

/// Writes text to `path` atomically (temporary file + rename). Throws ConicFileError.
void write_text_file_atomically(const std::filesystem::path& path, std::string_view text);

/// "automatic", "dense", "sparse" — the spelling used in files and results.
std::string_view backend_name(conic::Backend backend);

}  // namespace hoclbf::io
