// hoclbf::io — the files an SCvx run leaves behind (formats: docs/scvx.md §5)
//
//   <dir>/nodes.csv        the K nodes of the result (scvx::trajectory_csv layout)
//   <dir>/trajectory.csv   the dense single-shooting re-integration (same layout)
//   <dir>/summary.json     scvx::summary_json: status, t_f, fuel, margins, history, settings
//
// All three are rendered, then written to temporaries, then renamed into place: an error
// before the renames leaves no new file (io/atomic_file.hpp).
//
// Usage:
//   const hoclbf::scvx::Result& r = solver.solve();
//   hoclbf::io::write_scvx_outputs("results/scvx_szmuk", problem, settings, r,
//                                  hoclbf::scvx::reintegrate(problem, r, 10));
#pragma once

#include <filesystem>

#include "hoclbf/scvx/scvx.hpp"

namespace hoclbf::io {

/// Creates `dir` and writes nodes.csv, trajectory.csv (from `dense`; header only when it is
/// empty) and summary.json. Throws std::runtime_error naming the path on an I/O error.
void write_scvx_outputs(const std::filesystem::path& dir, const scvx::LandingProblem& problem,
                        const scvx::Settings& settings, const scvx::Result& result,
                        const scvx::Trajectory& dense);

}  // namespace hoclbf::io
