// hoclbf::io — the files a closed-loop run leaves behind (format: docs/simulation.md §Outputs)
//
//   <dir>/run.csv        one row per control step: t, x.<state>, u.<input>, V.<clf>, h.<cbf>,
//                        delta.<clf>, c.<clf>, p.<cbf coefficient>, status, policy,
//                        iterations, step_us, distance
//   <dir>/summary.json   outcome + reason, final state and error, worst margin of every
//                        safety function (control steps and sub-steps, with times), counts
//                        per status and per policy action, step-time median/p99/max, settings
//
// The folder is the run's: both files are written into a new folder beside it that replaces
// it as one unit, and a folder holding anything else is refused unless `force`
// (io/output_folder.hpp, docs/simulation.md §Output folders).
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
#include "hoclbf/io/output_folder.hpp"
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

/// What a run's folder holds: run.csv, summary.json and the figures the plot tools write beside
/// them by default (run.png, figure2.png), which describe the run they replace.
const OutputKind& run_output_kind();

/// check_output_folder(dir, run_output_kind(), force): call before the run.
void check_run_output_dir(const std::filesystem::path& dir, bool force = false);

/// Replaces `dir` by a folder holding run.csv and summary.json (both or neither; the old folder
/// stays as it was on an error). Throws std::runtime_error naming the path on an I/O error or
/// when `dir` holds other files and `force` is false.
/// `extra` (an object) is merged into summary.json's top level (e.g. a model's own figures).
RunOutputPaths write_run_outputs(const std::filesystem::path& dir, const RunInfo& info,
                                 const sim::SignalLayout& layout, const sim::RunLog& log,
                                 const sim::RunSummary& summary, const sim::LoopSettings& settings,
                                 const nlohmann::json& extra = nlohmann::json::object(),
                                 bool force = false);

}  // namespace hoclbf::io
