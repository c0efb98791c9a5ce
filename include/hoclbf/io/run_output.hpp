// hoclbf::io — the files a closed-loop run leaves behind (format: docs/simulation.md §Outputs)
//
//   <dir>/run.csv        one row per control step: t, x.<state>, u.<input>, V.<clf>, h.<cbf>,
//                        delta.<clf>, c.<clf>, p.<cbf coefficient>, status, policy,
//                        iterations, step_us, distance
//   <dir>/summary.json   outcome + reason, final state and error, worst margin of every
//                        safety function (control steps and sub-steps, with times), counts
//                        per status and per policy action, step-time median/p99/max, settings
//
// Both files are written to temporaries first and renamed into place only when both are
// complete, so an error never leaves a half-written file.
//
// Usage:
//   hoclbf::io::RunInfo info{.scenario_name = "example1", .scenario_file = "scenarios/e.toml",
//                            .model = "example1"};
//   auto paths = hoclbf::io::write_run_outputs("results/example1", info, loop.layout(),
//                                               loop.log(), summary, loop.settings());
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "hoclbf/io/atomic_file.hpp"  // write_file_atomically, used with these outputs
#include "hoclbf/sim/closed_loop.hpp"

namespace hoclbf::io {

struct RunInfo {
  std::string scenario_name;
  std::string scenario_file;
  std::string model;
  std::string controller_mode;
  std::string description;
};

struct RunOutputPaths {
  std::filesystem::path csv, summary;
};

/// Header + rows of run.csv.
std::string run_csv(const sim::SignalLayout& layout, const sim::RunLog& log);
/// The column names of run.csv, in order.
std::vector<std::string> run_csv_columns(const sim::SignalLayout& layout);
/// The summary.json document.
nlohmann::json run_summary_json(const RunInfo& info, const sim::SignalLayout& layout,
                                const sim::RunSummary& summary, const sim::LoopSettings& settings);

/// Creates `dir` and writes run.csv and summary.json (both or neither). Throws
/// std::runtime_error naming the path on an I/O error.
/// `extra` (an object) is merged into summary.json's top level (e.g. a model's own figures).
RunOutputPaths write_run_outputs(const std::filesystem::path& dir, const RunInfo& info,
                                 const sim::SignalLayout& layout, const sim::RunLog& log,
                                 const sim::RunSummary& summary, const sim::LoopSettings& settings,
                                 const nlohmann::json& extra = nlohmann::json::object());

}  // namespace hoclbf::io
