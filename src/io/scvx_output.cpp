// SCvx run outputs (include/hoclbf/io/scvx_output.hpp).
#include "hoclbf/io/scvx_output.hpp"

#include <stdexcept>
#include <string>
#include <system_error>

#include "hoclbf/io/output_folder.hpp"

namespace hoclbf::io {

const OutputKind& scvx_output_kind() {
  static const OutputKind kind{"hoclbf scvx", {"nodes.csv", "trajectory.csv", "summary.json"}};
  return kind;
}

void check_scvx_output_dir(const std::filesystem::path& dir, bool force) {
  check_output_folder(dir, scvx_output_kind(), force);
}

void write_scvx_outputs(const std::filesystem::path& dir, const scvx::LandingProblem& problem,
                        const scvx::Settings& settings, const scvx::Result& result,
                        const scvx::Trajectory& dense, bool force) {
  const std::string nodes = scvx::trajectory_csv(scvx::node_trajectory(result), problem);
  const std::string traj = scvx::trajectory_csv(dense, problem);
  const std::string summary = scvx::summary_json(problem, settings, result, dense);
  write_output_folder(dir, scvx_output_kind(), force,
                      {{"nodes.csv", nodes}, {"trajectory.csv", traj}, {"summary.json", summary}});
}

}  // namespace hoclbf::io
