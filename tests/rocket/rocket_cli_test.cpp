// The `hoclbf` program on rocket scenarios (docs/rocket.md §7): `hoclbf run` through the real
// simulator writes a summary that says landed with every step feasible and no sub-step
// violation; `hoclbf compare` tabulates one row per scenario with the documented columns.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string scenario(const char* name) {
  return std::string(HOCLBF_SCENARIO_DIR) + "/" + name;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("hoclbf_rocket_cli_" + name + "_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  return d;
}

int run_cli(const std::string& args) {
  const std::string cmd = std::string("\"") + HOCLBF_CLI + "\" " + args + " > /dev/null";
  return std::system(cmd.c_str());
}

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

TEST(RocketCli, RunSixtyDegreeSummarySaysLandedFeasibleAndSafe) {
  const fs::path out = fresh_dir("run");
  ASSERT_EQ(run_cli("run \"" + scenario("rocket_high_velocity_60deg.toml") + "\" --out \"" +
                    out.string() + "\""),
            0);
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in) << (out / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["outcome"], "landed") << j["reason"];
  EXPECT_EQ(j["scenario"]["model"], "rocket6dof");
  EXPECT_EQ(j["status_counts"]["infeasible"], 0);
  EXPECT_EQ(j["status_counts"]["ok"], j["steps"]);
  ASSERT_EQ(j["safety"].size(), 3u);
  for (const auto& m : j["safety"]) {
    EXPECT_FALSE(m["violated"].get<bool>()) << m["name"];
    ASSERT_TRUE(m["at_substeps"]["min"].is_number()) << m["name"];
    EXPECT_GE(m["at_substeps"]["min"].get<double>(), 0.0) << m["name"];
  }
  EXPECT_TRUE(fs::exists(out / "run.csv"));
  fs::remove_all(out);
}

TEST(RocketCli, CompareTwoScenariosWritesOneRowEachWithTheDocumentedColumns) {
  const fs::path out = fresh_dir("compare");
  ASSERT_EQ(run_cli("compare --quiet --out \"" + out.string() + "\" \"" +
                    scenario("rocket_high_velocity_60deg.toml") + "\" \"" +
                    scenario("rocket_glide_slope_90deg.toml") + "\""),
            0);
  const auto rows = read_csv(out / "comparison.csv");
  const std::vector<std::string> header{"scenario",        "controller",       "outcome",
                                        "time_of_flight",  "fuel_used",        "landing_error",
                                        "touchdown_speed", "min_glide_margin", "infeasible_steps",
                                        "failed_steps",    "step_median_us",   "step_p99_us"};
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], header);
  EXPECT_EQ(rows[1][0], "rocket_high_velocity_60deg");
  EXPECT_EQ(rows[2][0], "rocket_glide_slope_90deg");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), header.size()) << r;
    EXPECT_EQ(rows[r][1], "hoclbf");
    EXPECT_EQ(rows[r][2], "landed");
    EXPECT_EQ(rows[r][8], "0");
  }
  EXPECT_NE(rows[1][7], "");  // 60°: a glide-slope margin
  EXPECT_EQ(rows[2][7], "");  // 90°: no glide slope
  // The markdown table: header + separator + one line per run.
  std::ifstream md(out / "comparison.md");
  std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| rocket_high_velocity_60deg | hoclbf | landed |"), std::string::npos);
  EXPECT_NE(text.find("| rocket_glide_slope_90deg | hoclbf | landed |"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "rocket_glide_slope_90deg" / "summary.json"));
  fs::remove_all(out);
}

TEST(RocketCli, CompareAddsTheScvxRowWhenItsSummaryIsPresent) {
  const fs::path out = fresh_dir("scvx");
  fs::create_directories(out);
  std::ofstream(out / "scvx_summary.json")
      << R"({"scenario": "rocket_szmuk_70deg", "controller": "scvx", "outcome": "converged",
             "time_of_flight": 5.5, "fuel_used": 0.25, "landing_error": 0.0,
             "touchdown_speed": 0.1, "min_glide_margin": null, "infeasible_steps": 0,
             "failed_steps": 0, "step_median_us": 1234.5, "step_p99_us": null})";
  ASSERT_EQ(run_cli("compare --quiet --out \"" + out.string() + "\" \"" +
                    scenario("rocket_glide_slope_90deg.toml") + "\""),
            0);
  const auto rows = read_csv(out / "comparison.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2][0], "rocket_szmuk_70deg");
  EXPECT_EQ(rows[2][1], "scvx");
  EXPECT_EQ(rows[2][2], "converged");
  EXPECT_EQ(rows[2][3], "5.5");
  EXPECT_EQ(rows[2][7], "");
  fs::remove_all(out);
}

TEST(RocketCli, SweepRefusesMoreCellsThanItsMaximumBeforeRunning) {
  const fs::path out = fresh_dir("sweep_cells");
  fs::create_directories(out);
  const fs::path err = out / "stderr.txt";
  EXPECT_NE(
      run_cli("sweep --quiet --out \"" + out.string() + "\" --p1 1:1:1000000 --p2 1:1:1000000 \"" +
              scenario("rocket_high_velocity_60deg.toml") + "\" 2> \"" + err.string() + "\""),
      0);
  std::ifstream in(err);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("1000000 x 1000000 = 1000000000000 cells, more than the 10000"),
            std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(out / "feasibility_map.csv"));
  fs::remove_all(out);
}

TEST(RocketCli, SweepRejectsAMalformedGridNamingTheOption) {
  const fs::path out = fresh_dir("sweep");
  fs::create_directories(out);
  const fs::path err = out / "stderr.txt";
  EXPECT_NE(run_cli("sweep --quiet --out \"" + out.string() + "\" --p1 3:1:4 \"" +
                    scenario("rocket_high_velocity_60deg.toml") + "\" 2> \"" + err.string() + "\""),
            0);
  std::ifstream in(err);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("--p1 must be a:b:n"), std::string::npos) << text;
  EXPECT_NE(text.find("3:1:4"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out / "feasibility_map.csv"));
  fs::remove_all(out);
}

TEST(RocketCli, SweepWritesOneCellPerGridPoint) {
  const fs::path out = fresh_dir("sweep_grid");
  ASSERT_EQ(run_cli("sweep --quiet --out \"" + out.string() + "\" --p1 1:6:2 --p2 1:1:1 \"" +
                    scenario("rocket_high_velocity_60deg.toml") + "\""),
            0);
  const auto rows = read_csv(out / "feasibility_map.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0][0], "p1");
  EXPECT_EQ(rows[0][2], "feasible");
  EXPECT_EQ(rows[0][3], "landed");
  EXPECT_EQ(rows[1][0], "1");
  EXPECT_EQ(rows[2][0], "6");
  // At r = (3, 3, 4), v = (0, 0, -1.5), 60°: h = 10, ḣ = 2zż = −12. The HOCBF row needs
  // ḧ ≥ −p̃₁ḣ − p̃₂h: for (6, 1) that is 62, while ḧ = 2ż² + 2z z̈ − (2/3)(ρ̇² + ρρ̈) with
  // z̈ ≤ T_max/m − g = 1.5 and the gimbal-limited lateral part stays below ≈ 25 → infeasible
  // at t = 0; for (1, 1) it is 2 (hover already gives 4.5).
  EXPECT_EQ(rows[2][2], "0");
  EXPECT_EQ(rows[1][2], "1");
  fs::remove_all(out);
}

std::string data_file(const char* name) {
  return std::string(HOCLBF_ROCKET_DATA_DIR) + "/" + name;
}

// The exit status of `hoclbf ARGS` with stderr captured into `err`.
int run_cli_capturing_stderr(const std::string& args, const fs::path& err) {
  const std::string cmd =
      std::string("\"") + HOCLBF_CLI + "\" " + args + " > /dev/null 2> \"" + err.string() + "\"";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(RocketCli, TimeLimitExitsThree) {
  const fs::path out = fresh_dir("time_limit");
  fs::create_directories(out);
  EXPECT_EQ(
      run_cli_capturing_stderr("run --quiet \"" + scenario("rocket_high_velocity_60deg_base.toml") +
                                   "\" --out \"" + out.string() + "/run\"",
                               out / "err.txt"),
      3);
  fs::remove_all(out);
}

TEST(RocketCli, LandedThroughALeftConeExitsFourWithFallbackAndFirstFailureInTheSummary) {
  const fs::path out = fresh_dir("unsafe");
  fs::create_directories(out);
  EXPECT_EQ(run_cli_capturing_stderr("run --quiet \"" + data_file("infeasible_start_45deg.toml") +
                                         "\" --out \"" + out.string() + "/run\"",
                                     out / "err.txt"),
            4);
  const std::string err = read_text(out / "err.txt");
  EXPECT_NE(err.find("warning:"), std::string::npos) << err;
  EXPECT_NE(err.find("margin -"), std::string::npos) << err;
  std::ifstream in(out / "run" / "summary.json");
  ASSERT_TRUE(in);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["outcome"], "landed_unsafe") << j["reason"];
  EXPECT_EQ(j["violated"], nlohmann::json::array({"glide_slope"}));
  ASSERT_TRUE(j["first_failure"].is_object());
  EXPECT_EQ(j["first_failure"]["time"], 0.0);
  EXPECT_EQ(j["first_failure"]["status"], "infeasible");
  EXPECT_NE(j["first_failure"]["message"].get<std::string>().find("glide_slope HOCBF"),
            std::string::npos);
  EXPECT_GT(j["fallback"]["steps"].get<long>(), 0);
  EXPECT_GT(j["fallback"]["max_slack"].get<double>(), 0.0);
  EXPECT_EQ(j["failure_policy"]["actions"]["law_fallback"], j["fallback"]["steps"]);
  const auto& r = j["rocket"];
  EXPECT_GT(r["fuel_used"].get<double>(), 0.0);
  EXPECT_EQ(r["fallback_steps"], j["fallback"]["steps"]);
  EXPECT_FALSE(r["viability"]["viable"].get<bool>());
  EXPECT_LT(r["viability"]["margin"].get<double>(), 0.0);
  EXPECT_TRUE(r["missed_thresholds"].empty());
  fs::remove_all(out);
}

TEST(RocketCli, ArrivalOffAShrunkPadExitsTwoAndNamesTheMissedThreshold) {
  const fs::path out = fresh_dir("off_pad");
  fs::create_directories(out);
  std::string text = read_text(scenario("rocket_high_velocity_60deg.toml"));
  const std::string key = "pad_radius = 0.5";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "pad_radius = 0.01");
  {
    std::ofstream f(out / "small_pad.toml");
    f << text;
  }
  EXPECT_EQ(run_cli_capturing_stderr("run --quiet \"" + (out / "small_pad.toml").string() +
                                         "\" --out \"" + out.string() + "/run\"",
                                     out / "err.txt"),
            2);
  std::ifstream in(out / "run" / "summary.json");
  ASSERT_TRUE(in);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["outcome"], "failed");
  const auto& missed = j["rocket"]["missed_thresholds"];
  ASSERT_EQ(missed.size(), 1u) << missed;
  ASSERT_TRUE(missed.contains("pad_radius")) << missed;
  const double lateral = j["rocket"]["touchdown"]["lateral"].get<double>();
  EXPECT_EQ(missed["pad_radius"]["limit"], 0.01);
  EXPECT_NEAR(missed["pad_radius"]["excess"].get<double>(), lateral - 0.01, 1e-12);
  EXPECT_NEAR(j["rocket"]["landing_error"].get<double>(), lateral, 1e-12);
  EXPECT_TRUE(j["first_failure"].is_null());
  EXPECT_TRUE(j["rocket"]["viability"]["viable"].get<bool>());
  fs::remove_all(out);
}

}  // namespace
