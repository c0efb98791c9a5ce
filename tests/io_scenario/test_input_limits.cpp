// Input limits and located errors (docs/scenarios.md §Errors, §Limits): bounded file reads,
// quaternions in the CLI's loader, errors at the key that is wrong, campaign sizes.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hoclbf/io/campaign.hpp"
#include "hoclbf/io/input_file.hpp"
#include "hoclbf/io/scenario.hpp"
#include "hoclbf/io/scenario_rocket6dof.hpp"

namespace hoclbf::io {
namespace {

namespace fs = std::filesystem;

const fs::path kScenarios = HOCLBF_SOURCE_DIR "/scenarios";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The shipped 60 deg rocket file with the first line starting with `key` replaced.
std::string rocket_with(const std::string& key, const std::string& line) {
  std::string s = read_text(kScenarios / "rocket_glide_slope_60deg.toml");
  const std::size_t at = s.find("\n" + key);
  EXPECT_NE(at, std::string::npos) << key;
  const std::size_t end = s.find('\n', at + 1);
  return s.replace(at + 1, end - at - 1, line);
}

int line_of(const std::string& text, const std::string& line) {
  const std::size_t at = text.find("\n" + line);
  return 2 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

std::string error_of(const std::string& text) {
  register_rocket6dof_model();
  try {
    parse_scenario(text, "r.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("hoclbf_limits_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

TEST(InputFile, AnEndlessStreamIsRefusedAtTheLimit) {
  try {
    (void)read_input_file("/dev/zero", "scenario", 1 << 16);
    FAIL() << "no error";
  } catch (const InputFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/dev/zero: the file is larger than the limit of scenario files, 65536 bytes");
  }
}

TEST(InputFile, ALargeRegularFileIsRefusedBeforeItIsRead) {
  TempDir dir;
  const fs::path big = dir.path() / "big.toml";
  std::ofstream(big) << "x";
  fs::resize_file(big, kMaxTomlFileBytes + 1);  // sparse: no 16 MiB written
  try {
    (void)load_scenario(big);
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), big.string() +
                                         ": the file is larger than the limit of scenario "
                                         "files, 16 MiB (16777216 bytes)");
  }
}

TEST(InputFile, AFileAtTheLimitIsRead) {
  TempDir dir;
  const fs::path f = dir.path() / "f.txt";
  std::ofstream(f) << std::string(1000, 'a');
  EXPECT_EQ(read_input_file(f, "test", 1000).size(), 1000u);
  EXPECT_THROW((void)read_input_file(f, "test", 999), InputFileError);
}

TEST(InputFile, ADirectoryIsNamedAsOne) {
  TempDir dir;
  try {
    (void)load_scenario(dir.path());
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              dir.path().string() + ": cannot read the scenario file: it is a directory");
  }
}

TEST(RocketQuaternion, ZeroQuaternionIsAnErrorAtItsLine) {
  const std::string text = rocket_with("q =", "q = [0.0, 0.0, 0.0, 0.0]");
  EXPECT_EQ(error_of(text), "r.toml:" + std::to_string(line_of(text, "q = [0.0")) +
                                ": initial.q: must be a unit quaternion (norm within 1e-06 of "
                                "1), got norm 0");
}

TEST(RocketQuaternion, NonUnitQuaternionIsAnError) {
  const std::string text = rocket_with("q =", "q = [2.0, 0.0, 0.0, 0.0]");
  EXPECT_NE(error_of(text).find("initial.q: must be a unit quaternion"), std::string::npos);
}

TEST(RocketQuaternion, RoundedQuaternionIsNormalised) {
  register_rocket6dof_model();
  const Scenario sc =
      parse_scenario(rocket_with("q =", "q = [0.9659258, 0.0, 0.258819, 0.0]"), "r.toml");
  EXPECT_NEAR(sc.x0.segment<4>(7).norm(), 1.0, 1e-15);
  EXPECT_NEAR(sc.x0(7), 0.9659258 / std::hypot(0.9659258, 0.258819), 1e-15);
}

TEST(RocketCrossField, ARocketSettingIsReportedAtItsOwnKey) {
  // rate_fixed > 0 is the rocket's own check (models::validate), not the generic reader's.
  const std::string text = rocket_with("rate_fixed = 0.1", "rate_fixed = 0.0");
  const std::string e = error_of(text);
  EXPECT_EQ(
      e.rfind("r.toml:" + std::to_string(line_of(text, "rate_fixed = 0.0")) +
                  ": controller.clf.position.rate_fixed: rocket settings: position.rate_fixed",
              0),
      0u)
      << e;
}

TEST(CampaignLimits, RunsBeyondTheMaximumAreRefused) {
  const std::string text = "[campaign]\nscenario = \"" + (kScenarios / "example1.toml").string() +
                           "\"\nruns = 9223372036854775807\n";
  try {
    (void)parse_campaign(text, "c.toml");
    FAIL() << "no error";
  } catch (const CampaignError& e) {
    EXPECT_EQ(std::string(e.what()),
              "c.toml:3: campaign.runs: must be <= 1000000, got 9223372036854775807");
  }
}

TEST(CampaignLimits, AMissingCampaignTableIsLocated) {
  try {
    (void)parse_campaign("[dispersions]\n", "c.toml");
    FAIL() << "no error";
  } catch (const CampaignError& e) {
    EXPECT_EQ(std::string(e.what()), "c.toml:1: campaign: is required (a table)");
  }
}

}  // namespace
}  // namespace hoclbf::io
