// hoclbf::io — writing files whole: a reader of the target sees the old file or the new one,
// never a half-written one, and an error leaves no new file and no temporary behind.
//
// The content goes to a hidden temporary in the target's folder (".<name>.tmp.<pid>.<n>"),
// which is then renamed over the target (atomic on POSIX within one file system). No fsync:
// this protects against errors and concurrent readers, not against a power cut. Errors are
// std::runtime_error whose message names the target and the system's reason, e.g.
// "out/run.csv: cannot rename the temporary file into place: Is a directory".
//
// Signals: while a temporary exists (from a StagedFile's construction to its commit or
// destruction) the writing thread holds SIGINT, SIGTERM, SIGHUP and SIGUSR1 (TerminationHold).
// A signal arriving then takes effect once the file is in place or removed, so a Ctrl-C or a
// `kill` never leaves a temporary behind. The hoclbf program writes from its only thread (the
// campaign's workers are joined first), so the hold covers the process. A signal that cannot
// be held (SIGKILL, a crash) can leave a hidden ".<name>.tmp.<pid>.<n>" file.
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

/// Holds (blocks) SIGINT, SIGTERM, SIGHUP and SIGUSR1 in the calling thread for its lifetime;
/// nested holds release the signals when the outermost one ends, and a signal that arrived
/// meanwhile is delivered then (with whatever disposition the program set: the default ends
/// the process, the campaign's handler sets its stop flag). Not copyable; per thread.
class TerminationHold {
 public:
  TerminationHold() noexcept;
  ~TerminationHold();
  TerminationHold(const TerminationHold&) = delete;
  TerminationHold& operator=(const TerminationHold&) = delete;
};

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
  bool held_ = false;     ///< this object holds one TerminationHold level (while pending_)
};

/// Writes all of `content` to the open descriptor `fd` and closes it, retrying interrupted
/// writes. Returns 0, or the errno of the first failed write or of the close.
int write_all_and_close(int fd, std::string_view content) noexcept;

/// Writes `content` to `path` as a whole (StagedFile + commit). Throws std::runtime_error
/// naming `path` and the reason. The folder must exist.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace hoclbf::io
