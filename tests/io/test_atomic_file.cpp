// io::write_file_atomically and io::StagedFile (include/hoclbf/io/atomic_file.hpp): the content
// arrives whole, no temporary is left in any case, and a failure names the target and the
// system's reason.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hoclbf/io/atomic_file.hpp"
#include "scratch_files.hpp"

namespace {

namespace fs = std::filesystem;
using hoclbf::io::StagedFile;
using hoclbf::io::write_file_atomically;

fs::path scratch_dir() {
  return hoclbf_test::scratch_dir("hoclbf_atomic");
}
using hoclbf_test::names_in;
using hoclbf_test::read_text;

std::string error_of(const fs::path& path, const std::string& content) {
  try {
    write_file_atomically(path, content);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(WriteFileAtomically, ContentArrivesCompleteAndNoTemporaryIsLeft) {
  const fs::path dir = scratch_dir();
  std::string content(1 << 20, '\0');  // 1 MiB, every byte value, NULs included
  for (std::size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>(i * 7 % 256);
  write_file_atomically(dir / "big.bin", content);
  EXPECT_EQ(read_text(dir / "big.bin"), content);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"big.bin"});
  fs::remove_all(dir);
}

TEST(WriteFileAtomically, ReplacesAnExistingFileWhole) {
  const fs::path dir = scratch_dir();
  write_file_atomically(dir / "a.txt", "first version, longer");
  write_file_atomically(dir / "a.txt", "second");
  EXPECT_EQ(read_text(dir / "a.txt"), "second");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"a.txt"});
  fs::remove_all(dir);
}

TEST(WriteFileAtomically, EmptyContentGivesAnEmptyFile) {
  const fs::path dir = scratch_dir();
  write_file_atomically(dir / "empty.txt", "");
  EXPECT_TRUE(fs::exists(dir / "empty.txt"));
  EXPECT_EQ(fs::file_size(dir / "empty.txt"), 0u);
  fs::remove_all(dir);
}

TEST(WriteFileAtomically, UnwritableFolderGivesAnErrorNamingThePathAndTheReason) {
  // The "folder" is a regular file: no temporary can be created in it (also as root).
  const fs::path dir = scratch_dir();
  write_file_atomically(dir / "plain", "x");
  const fs::path target = dir / "plain" / "out.txt";
  const std::string msg = error_of(target, "data");
  EXPECT_EQ(msg.rfind(target.string() + ": cannot create the temporary file ", 0), 0u) << msg;
  EXPECT_NE(msg.find("Not a directory"), std::string::npos) << msg;
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"plain"});
  fs::remove_all(dir);
}

TEST(WriteFileAtomically, FailedRenameReportsItsOwnReasonAndLeavesNoTemporary) {
  // A non-empty folder where the file should go: the temporary is written, the rename fails.
  // The reason is the rename's (the clean-up must not replace it with "Success").
  const fs::path dir = scratch_dir();
  fs::create_directories(dir / "out.txt" / "inside");
  const std::string msg = error_of(dir / "out.txt", "data");
  EXPECT_EQ(msg, (dir / "out.txt").string() +
                     ": cannot rename the temporary file into place: Is a directory");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.txt"});
  fs::remove_all(dir);
}

TEST(StagedFile, UncommittedTemporaryIsRemovedAndTheTargetUntouched) {
  const fs::path dir = scratch_dir();
  write_file_atomically(dir / "a.txt", "old");
  {
    StagedFile staged(dir / "a.txt", "new");
    EXPECT_TRUE(fs::exists(staged.temporary()));
    EXPECT_EQ(staged.temporary().parent_path(), dir);
    EXPECT_EQ(read_text(dir / "a.txt"), "old");
  }
  EXPECT_EQ(read_text(dir / "a.txt"), "old");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"a.txt"});
  fs::remove_all(dir);
}

TEST(StagedFile, CommitMovesTheContentIntoPlace) {
  const fs::path dir = scratch_dir();
  StagedFile a(dir / "a.csv", "1,2\n"), b(dir / "b.json", "{}\n");
  EXPECT_FALSE(fs::exists(dir / "a.csv"));
  a.commit();
  b.commit();
  b.commit();  // a second commit does nothing
  EXPECT_EQ(read_text(dir / "a.csv"), "1,2\n");
  EXPECT_EQ(read_text(dir / "b.json"), "{}\n");
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"a.csv", "b.json"}));
  fs::remove_all(dir);
}

}  // namespace
