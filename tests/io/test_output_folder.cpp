// io::check_output_folder / write_output_folder (include/hoclbf/io/output_folder.hpp): a folder
// is replaced as one unit, never mixes two commands' files, refuses foreign files unless
// forced, and leaves no hidden folder or temporary behind on an error or a SIGTERM.
#include "hoclbf/io/output_folder.hpp"
#include "scratch_files.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hoclbf/io/atomic_file.hpp"

namespace {

namespace fs = std::filesystem;
using hoclbf::io::check_output_folder;
using hoclbf::io::output_name_error;
using hoclbf::io::OutputKind;
using hoclbf::io::write_output_folder;

fs::path scratch_dir() {
  return hoclbf_test::scratch_dir("hoclbf_outdir");
}
using hoclbf_test::names_in;
using hoclbf_test::read_text;

const OutputKind kRun{"hoclbf run", {"run.csv", "summary.json", "run.png"}};

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

TEST(OutputFolder, NewFolderHoldsExactlyTheFilesAndNothingIsLeftBeside) {
  const fs::path root = scratch_dir();
  write_output_folder(root / "a" / "x", kRun, false,
                      {{"run.csv", "t\n0\n"}, {"summary.json", "{}\n"}});
  EXPECT_EQ(names_in(root / "a"), std::vector<std::string>{"x"});
  EXPECT_EQ(names_in(root / "a" / "x"), (std::vector<std::string>{"run.csv", "summary.json"}));
  EXPECT_EQ(read_text(root / "a" / "x" / "run.csv"), "t\n0\n");
  fs::remove_all(root);
}

TEST(OutputFolder, PreviousOutputOfTheSameCommandIsReplacedWhole) {
  const fs::path root = scratch_dir();
  const fs::path dir = root / "x";
  fs::create_directories(dir);
  write_text(dir / "run.csv", "old\n");
  write_text(dir / "summary.json", "old\n");
  write_text(dir / "run.png", "old figure");  // owned: describes the run it replaces
  write_output_folder(dir, kRun, false, {{"run.csv", "new\n"}, {"summary.json", "{\"n\":1}\n"}});
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"run.csv", "summary.json"}));
  EXPECT_EQ(read_text(dir / "run.csv"), "new\n");
  EXPECT_EQ(names_in(root), std::vector<std::string>{"x"});
  fs::remove_all(root);
}

TEST(OutputFolder, AnotherCommandsFileIsRefusedNamingItAndTheFolderIsUntouched) {
  const fs::path root = scratch_dir();
  const fs::path dir = root / "x";
  fs::create_directories(dir);
  write_text(dir / "nodes.csv", "scvx\n");  // an SCvx run's output
  write_text(dir / "summary.json", "scvx\n");
  try {
    write_output_folder(dir, kRun, false, {{"run.csv", "new\n"}, {"summary.json", "new\n"}});
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("holds \"nodes.csv\", which hoclbf run does not write"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_output_folder(dir, kRun, false), std::runtime_error);
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"nodes.csv", "summary.json"}));
  EXPECT_EQ(read_text(dir / "summary.json"), "scvx\n");
  EXPECT_EQ(names_in(root), std::vector<std::string>{"x"});
  fs::remove_all(root);
}

TEST(OutputFolder, ForceReplacesAFolderWithForeignFiles) {
  const fs::path root = scratch_dir();
  const fs::path dir = root / "x";
  fs::create_directories(dir / "sub");
  write_text(dir / "nodes.csv", "scvx\n");
  EXPECT_NO_THROW(check_output_folder(dir, kRun, true));
  write_output_folder(dir, kRun, true, {{"run.csv", "new\n"}, {"summary.json", "{}\n"}});
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"run.csv", "summary.json"}));
  EXPECT_EQ(names_in(root), std::vector<std::string>{"x"});
  fs::remove_all(root);
}

TEST(OutputFolder, APathThatIsAFileIsRefused) {
  const fs::path root = scratch_dir();
  write_text(root / "x", "a file");
  try {
    check_output_folder(root / "x", kRun, true);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exists and is not a folder"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(read_text(root / "x"), "a file");
  fs::remove_all(root);
}

TEST(OutputFolder, TheWorkingFolderItsParentsAndHomeAreRefusedEvenWithForce) {
  const fs::path root = scratch_dir();
  const fs::path old = fs::current_path();
  fs::create_directories(root / "w");
  fs::current_path(root / "w");
  EXPECT_THROW(check_output_folder(".", kRun, true), std::runtime_error);
  EXPECT_THROW(check_output_folder("..", kRun, true), std::runtime_error);
  EXPECT_THROW(check_output_folder("/", kRun, true), std::runtime_error);
  EXPECT_NO_THROW(check_output_folder("out", kRun, false));
  fs::current_path(old);
  const char* home = std::getenv("HOME");
  if (home != nullptr && *home != '\0' && fs::is_directory(home)) {
    EXPECT_THROW(check_output_folder(home, kRun, true), std::runtime_error);
  }
  EXPECT_EQ(names_in(root / "w"), std::vector<std::string>{});  // the probe left nothing
  fs::remove_all(root);
}

TEST(OutputFolder, AFailedWriteLeavesTheOldFolderAndNoHiddenFolder) {
  const fs::path root = scratch_dir();
  const fs::path dir = root / "x";
  fs::create_directories(dir);
  write_text(dir / "run.csv", "old\n");
  // The second file's name is refused after the first was written into the new folder.
  EXPECT_THROW(write_output_folder(dir, kRun, false, {{"run.csv", "new\n"}, {"../escape", "x"}}),
               std::invalid_argument);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"run.csv"});
  EXPECT_EQ(read_text(dir / "run.csv"), "old\n");
  EXPECT_EQ(names_in(root), std::vector<std::string>{"x"});
  fs::remove_all(root);
}

// The system's reason is captured right after the failing call (not "Success").
TEST(OutputFolder, AnUnwritablePlaceIsAnErrorWithTheSystemsReason) {
  const fs::path root = scratch_dir();
  const fs::path dir = root / std::string(250, 'n');  // ".<name>.tmp.<pid>.<n>" is too long
  try {
    check_output_folder(dir, kRun, false);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create a folder beside the output folder"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(": File name too long"), std::string::npos) << e.what();
  }
  EXPECT_EQ(names_in(root), std::vector<std::string>{});
  fs::remove_all(root);
}

TEST(OutputFolder, FilesInSubFoldersAreWritten) {
  const fs::path root = scratch_dir();
  const OutputKind campaign{"hoclbf campaign", {"campaign.csv", "runs"}};
  write_output_folder(root / "c", campaign, false,
                      {{"runs/3/run.csv", "r\n"}, {"campaign.csv", "c\n"}});
  EXPECT_EQ(read_text(root / "c" / "runs" / "3" / "run.csv"), "r\n");
  EXPECT_EQ(names_in(root / "c"), (std::vector<std::string>{"campaign.csv", "runs"}));
  fs::remove_all(root);
}

TEST(OutputFolder, NamesThatLeaveTheOutputRootAreErrors) {
  for (const char* bad : {"", ".", "..", "../x", "a/b", "a\\b", "x\ny"})
    EXPECT_FALSE(output_name_error(bad).empty()) << bad;
  EXPECT_FALSE(output_name_error(std::string(256, 'a')).empty());
  for (const char* good : {"szmuk", "paper60", "my run", "a.b-c_d", "..x"})
    EXPECT_EQ(output_name_error(good), "") << good;
}

// A child process rewrites an output folder (and a plain file) in a loop until the parent
// kills it with SIGTERM at a time of its own; afterwards there must be no hidden folder or
// temporary, and the folder must be one complete version (both files of the same pass).
TEST(OutputFolder, SigtermWhileWritingLeavesNoTemporaryAndNoMix) {
  const fs::path root = scratch_dir();
  const std::string big(4 << 20, 'x');  // makes each pass take a while
  for (int trial = 0; trial < 12; ++trial) {
    const fs::path dir = root / ("x" + std::to_string(trial));
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      std::signal(SIGTERM, SIG_DFL);
      for (long pass = 0;; ++pass) {
        const std::string tag = std::to_string(pass) + "\n";
        const std::string csv = tag + big;
        write_output_folder(dir, kRun, false, {{"run.csv", csv}, {"summary.json", tag}});
        hoclbf::io::write_file_atomically(root / ("plain" + std::to_string(trial)), csv);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20 + 7 * trial));
    ::kill(child, SIGTERM);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    for (const std::string& n : names_in(root))
      EXPECT_NE(n.front(), '.') << "left behind: " << n << " (trial " << trial << ")";
    if (fs::exists(dir)) {
      ASSERT_EQ(names_in(dir), (std::vector<std::string>{"run.csv", "summary.json"}));
      const std::string csv = read_text(dir / "run.csv");
      const std::string tag = read_text(dir / "summary.json");
      EXPECT_EQ(csv.size(), tag.size() + big.size());
      EXPECT_EQ(csv.substr(0, tag.size()), tag) << "run.csv and summary.json of different passes";
    }
  }
  fs::remove_all(root);
}

}  // namespace
