// hoclbf::io — writing files whole: a reader of the target sees the old file or the new one,
// never a half-written one, and an error leaves no new file and no temporary behind.
//
// The content goes to a hidden temporary in the target's folder (".<name>.tmp.<pid>.<n>"),
// which is then renamed over the target (atomic on POSIX within one file system). No fsync:
// this protects against errors and concurrent readers, not against a power cut. Errors are
// std::runtime_error whose message names the target and the system's reason, e.g.
// "out/run.csv: cannot rename the temporary file into place: Is a directory".
//
// Usage:
//   hoclbf::io::write_file_atomically("out/summary.json", text);
//   // Several files that must appear together: stage them all, then commit them all.
//   hoclbf::io::StagedFile a("out/a.csv", csv), b("out/b.json", json);
//   a.commit();
//   b.commit();   // a temporary never committed is removed by the destructor
#pragma once

#include <filesystem>
#include <string_view>

namespace hoclbf::io {

/// A file written to a temporary next to its target and moved into place by commit().
class StagedFile {
 public:
  /// Writes `content` whole to a new temporary in target's folder. Throws std::runtime_error
  /// (naming target and the reason) when the temporary cannot be created or written.
  StagedFile(std::filesystem::path target, std::string_view content);
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  StagedFile(StagedFile&& other) noexcept;
  StagedFile& operator=(StagedFile&&) = delete;
  /// Removes the temporary unless it was committed.
  ~StagedFile();

  /// Renames the temporary over the target (replacing an existing file). Throws
  /// std::runtime_error naming the target and the reason; the temporary is removed then.
  /// Later calls, after a success or a failure, do nothing.
  void commit();

  const std::filesystem::path& target() const noexcept { return target_; }
  const std::filesystem::path& temporary() const noexcept { return temporary_; }

 private:
  std::filesystem::path target_, temporary_;
  bool pending_ = false;  ///< the temporary exists and is ours to rename or remove
};

/// Writes `content` to `path` as a whole (StagedFile + commit). Throws std::runtime_error
/// naming `path` and the reason. The folder must exist.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace hoclbf::io
