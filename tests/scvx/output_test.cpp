// SCvx outputs (docs/scvx.md §5): the CSV has the closed-loop run layout and reads back to
// the trajectory; the summary is valid JSON (parsed by nlohmann::json) with the required
// fields; io::write_scvx_outputs leaves the three files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "hoclbf/io/scvx_output.hpp"
#include "hoclbf/scvx/scvx.hpp"

namespace {

using namespace hoclbf::scvx;

// A result without a solve: the straight-line guess as the "trajectory" (the writers only
// format what they are given).
Result guess_result(const LandingProblem& p, const Settings& s) {
  Solver solver;
  solver.setup(p, s);
  Result r;
  solver.initial_guess(r.X, r.U, r.sigma);
  for (int k = 0; k < s.K; ++k) r.X.col(k) = from_frame(s.velocity_frame, r.X.col(k));
  r.status = Status::MaxIterations;
  r.iterations = 2;
  r.history.resize(2);
  r.history[0].iteration = 1;
  r.history[1].iteration = 2;
  return r;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

TEST(ScvxOutput, CsvHeaderUsesTheRunLayoutColumnNames) {
  const LandingProblem p = szmuk_case();
  Settings s;
  s.K = 5;
  const std::string csv = trajectory_csv(node_trajectory(guess_result(p, s)), p);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header,
            "t,x.m,x.r_x,x.r_y,x.r_z,x.v_x,x.v_y,x.v_z,x.q_0,x.q_1,x.q_2,x.q_3,x.w_x,x.w_y,x.w_z,"
            "u.T_x,u.T_y,u.T_z,u.tau_roll,thrust_norm,gimbal_deg,tilt_deg,glide_margin,node");
}

TEST(ScvxOutput, CsvRowsReadBackToTheTrajectory) {
  const LandingProblem p = szmuk_case();
  Settings s;
  s.K = 5;
  const Trajectory tr = node_trajectory(guess_result(p, s));
  std::stringstream in(trajectory_csv(tr, p));
  std::string line;
  std::getline(in, line);
  int row = 0;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), trajectory_csv_columns().size());
    EXPECT_EQ(std::strtod(cells[0].c_str(), nullptr), tr.t(row));
    for (int i = 0; i < kNx; ++i)
      EXPECT_EQ(std::strtod(cells[1 + i].c_str(), nullptr), tr.x(i, row));
    for (int i = 0; i < kNu; ++i)
      EXPECT_EQ(std::strtod(cells[15 + i].c_str(), nullptr), tr.u(i, row));
    EXPECT_NEAR(std::strtod(cells[15 + kNu].c_str(), nullptr), tr.u.col(row).head<3>().norm(),
                1e-15);
    EXPECT_EQ(std::stoi(cells.back()), row);
    ++row;
  }
  EXPECT_EQ(row, 5);
}

TEST(ScvxOutput, SummaryIsJsonWithTheRequiredFields) {
  const LandingProblem p = szmuk_case();
  Settings s;
  s.K = 5;
  const Result r = guess_result(p, s);
  const Trajectory dense = reintegrate(p, r, 4);
  const auto j = nlohmann::json::parse(summary_json(p, s, r, dense));
  EXPECT_EQ(j.at("status"), "max_iterations");
  EXPECT_EQ(j.at("iterations"), 2);
  EXPECT_DOUBLE_EQ(j.at("t_f").get<double>(), r.sigma);
  EXPECT_DOUBLE_EQ(j.at("final_mass").get<double>(), r.X(0, 4));
  EXPECT_DOUBLE_EQ(j.at("fuel").get<double>(), p.x_initial(0) - r.X(0, 4));
  for (const char* k : {"defect", "nu_norm1", "trust_region_sum", "last_socp_status"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"setup", "total", "discretisation", "socp"})
    EXPECT_TRUE(j.at("time_s").contains(k)) << k;
  EXPECT_EQ(j.at("history").size(), 2u);
  EXPECT_EQ(j.at("reintegration").at("samples"), 4 * 4 + 1);
  EXPECT_EQ(j.at("settings").at("K"), 5);
}

TEST(ScvxOutput, DenseTrajectoryHasEveryNodeAsASample) {
  const LandingProblem p = szmuk_case();
  Settings s;
  s.K = 5;
  const Trajectory dense = reintegrate(p, guess_result(p, s), 3);
  ASSERT_EQ(dense.t.size(), 4 * 3 + 1);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(dense.node(3 * k), k);
  EXPECT_EQ(dense.node(1), -1);
}

TEST(ScvxOutput, WriteScvxOutputsLeavesTheThreeFilesAndNoTemporary) {
  const LandingProblem p = szmuk_case();
  Settings s;
  s.K = 5;
  const Result r = guess_result(p, s);
  const auto dir = std::filesystem::temp_directory_path() / "hoclbf_scvx_output_test";
  std::filesystem::remove_all(dir);
  hoclbf::io::write_scvx_outputs(dir, p, s, r, reintegrate(p, r, 2));
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"nodes.csv", "summary.json", "trajectory.csv"}));
  std::filesystem::remove_all(dir);
}

}  // namespace
