// `hoclbf solve FILE.json [--verbose] [--output result.json] [--backend B]`: solves one conic
// problem file (docs/conic-json.md) and prints the result as JSON.
//
// Exit codes (documented in docs/conic-json.md, "Exit codes of hoclbf solve"):
//   0 solved or almost_solved, 1 bad input (file, data, options), 2 (almost) primal
//   infeasible, 3 (almost) dual infeasible, 4 any other unsolved status.
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "command_registry.hpp"
#include "hoclbf/conic/solver.hpp"
#include "hoclbf/io/conic_json.hpp"

namespace {

using hoclbf::conic::Status;

struct SolveOptions {
  std::string file;
  std::string output;
  std::string backend;
  bool verbose = false;
};

int exit_code(Status status) {
  switch (status) {
    case Status::Solved:
    case Status::AlmostSolved:
      return 0;
    case Status::PrimalInfeasible:
    case Status::AlmostPrimalInfeasible:
      return 2;
    case Status::DualInfeasible:
    case Status::AlmostDualInfeasible:
      return 3;
    case Status::Unsolved:
    case Status::MaxIterations:
    case Status::TimeLimit:
    case Status::NumericalError:
    case Status::InvalidData:
      return 4;
  }
  return 4;
}

int run_solve(const SolveOptions& opts) {
  auto file = hoclbf::io::read_conic_problem(opts.file);
  if (opts.verbose) file.settings.verbose = 1;
  if (opts.backend == "automatic") file.settings.backend = hoclbf::conic::Backend::Automatic;
  if (opts.backend == "dense") file.settings.backend = hoclbf::conic::Backend::Dense;
  if (opts.backend == "sparse") file.settings.backend = hoclbf::conic::Backend::Sparse;

  hoclbf::conic::Solver solver;
  try {
    solver.setup(file.problem, file.settings);
  } catch (const hoclbf::conic::InvalidProblem& e) {
    // The solver names the field; the user also needs to know which file it came from.
    throw std::runtime_error(opts.file + ": " + e.what());
  }
  const auto& result = solver.solve();

  hoclbf::io::Json out = hoclbf::io::Json::object();
  out["problem"] = file.name.empty() ? opts.file : file.name;
  const hoclbf::io::Json fields = hoclbf::io::result_to_json(result);
  for (const auto& [key, value] : fields.items()) out[key] = value;
  const std::string text = hoclbf::io::format_json(out);
  if (opts.output.empty()) {
    std::cout << text << std::flush;
  } else {
    hoclbf::io::write_text_file_atomically(opts.output, text);
  }
  return exit_code(result.status);
}

const hoclbf::app::CommandRegistrar registrar{
    "solve", "Solve a conic problem file (docs/conic-json.md) and print the result as JSON",
    [](CLI::App& sub) {
      auto opts = std::make_shared<SolveOptions>();
      sub.add_option("file", opts->file, "problem file (JSON, docs/conic-json.md)")->required();
      sub.add_flag("-v,--verbose", opts->verbose, "print the solver's iteration table to stdout");
      sub.add_option("-o,--output", opts->output,
                     "write the result JSON to this file (atomically) instead of stdout");
      sub.add_option("--backend", opts->backend, "override the file's KKT backend")
          ->check(CLI::IsMember({"automatic", "dense", "sparse"}));
      sub.footer(
          "Exit codes: 0 solved or almost_solved, 1 bad input, 2 primal infeasible, 3 dual "
          "infeasible (unbounded), 4 other unsolved status (max_iterations, time_limit, "
          "numerical_error, invalid_data).");
      return [opts]() -> int { return run_solve(*opts); };
    }};

}  // namespace
