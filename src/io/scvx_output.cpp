// SCvx run outputs (include/hoclbf/io/scvx_output.hpp).
#include "hoclbf/io/scvx_output.hpp"

#include <stdexcept>
#include <string>
#include <system_error>

#include "hoclbf/io/atomic_file.hpp"

namespace hoclbf::io {

void write_scvx_outputs(const std::filesystem::path& dir, const scvx::LandingProblem& problem,
                        const scvx::Settings& settings, const scvx::Result& result,
                        const scvx::Trajectory& dense) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(dir.string() + ": cannot create the output folder: " + ec.message());
  const std::string nodes = scvx::trajectory_csv(scvx::node_trajectory(result), problem);
  const std::string traj = scvx::trajectory_csv(dense, problem);
  const std::string summary = scvx::summary_json(problem, settings, result, dense);
  StagedFile files[] = {
      {dir / "nodes.csv", nodes}, {dir / "trajectory.csv", traj}, {dir / "summary.json", summary}};
  for (StagedFile& f : files) f.commit();
}

}  // namespace hoclbf::io
