// hoclbf::io — the files an SCvx run leaves behind (formats: docs/scvx.md §5)
//
//   <dir>/nodes.csv        the K nodes of the result (scvx::trajectory_csv layout)
//   <dir>/trajectory.csv   the dense single-shooting re-integration (same layout)
//   <dir>/summary.json     scvx::summary_json: status, t_f, fuel, margins, history, settings
//
// All three are rendered, then written into a new folder that replaces `dir` as one unit; a
// folder holding anything else is refused unless `force` (io/output_folder.hpp).
//
// Usage:
//   const hoclbf::scvx::Result& r = solver.solve();
//   hoclbf::io::write_scvx_outputs("results/scvx_szmuk", problem, settings, r,
//                                  hoclbf::scvx::reintegrate(problem, r, 10));
#pragma once

#include <filesystem>

#include "hoclbf/io/output_folder.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::io {

/// What an SCvx run's folder holds: nodes.csv, trajectory.csv, summary.json.
const OutputKind& scvx_output_kind();

/// check_output_folder(dir, scvx_output_kind(), force): call before the solve.
void check_scvx_output_dir(const std::filesystem::path& dir, bool force = false);

/// Replaces `dir` by a folder holding nodes.csv, trajectory.csv (from `dense`; header only when
/// it is empty) and summary.json. Throws std::runtime_error naming the path on an I/O error or
/// when `dir` holds other files and `force` is false; the old folder is then unchanged.
void write_scvx_outputs(const std::filesystem::path& dir, const scvx::LandingProblem& problem,
                        const scvx::Settings& settings, const scvx::Result& result,
                        const scvx::Trajectory& dense, bool force = false);

}  // namespace hoclbf::io
