// Whole-file writes through a temporary and a rename (include/hoclbf/io/atomic_file.hpp).
#include "hoclbf/io/atomic_file.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <system_error>

namespace hoclbf::io {

namespace {

// The depth of the calling thread's TerminationHold levels and the mask to restore.
thread_local int hold_depth = 0;
thread_local sigset_t hold_saved;

void hold_acquire() noexcept {
  if (hold_depth++ > 0) return;
  sigset_t block;
  sigemptyset(&block);
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGUSR1}) sigaddset(&block, s);
  pthread_sigmask(SIG_BLOCK, &block, &hold_saved);
}

void hold_release() noexcept {
  if (hold_depth <= 0 || --hold_depth > 0) return;
  // A signal that arrived meanwhile is delivered here, after the clean-up.
  pthread_sigmask(SIG_SETMASK, &hold_saved, nullptr);
}

// The text of an errno value, captured right after the failing call: any later call (the
// clean-up of the temporary among them) may overwrite errno.
std::string reason(int error) {
  return std::generic_category().message(error);
}

[[noreturn]] void fail(const std::filesystem::path& target, const std::string& what, int error) {
  // Built by appends: GCC 12 reports a false -Wrestrict for `"lit" + std::string&&`.
  std::string msg = target.string();
  msg += ": ";
  msg += what;
  msg += ": ";
  msg += reason(error);
  throw std::runtime_error(msg);
}

std::filesystem::path temporary_name(const std::filesystem::path& target, unsigned n) {
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp.";
  name += std::to_string(static_cast<long>(::getpid()));
  name += ".";
  name += std::to_string(n);
  return target.parent_path() / name;
}

// Creates a temporary that did not exist before (O_EXCL: never someone else's file); a
// counter keeps the names of concurrent writers in one process apart.
int create_temporary(const std::filesystem::path& target, std::filesystem::path& tmp) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0;; ++attempt) {
    tmp = temporary_name(target, counter++);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    const int error = errno;
    if (error != EEXIST || attempt >= 100)  // EEXIST: a stale temporary of a dead process
      fail(target, "cannot create the temporary file " + tmp.string(), error);
  }
}

}  // namespace

TerminationHold::TerminationHold() noexcept {
  hold_acquire();
}
TerminationHold::~TerminationHold() {
  hold_release();
}

int write_all_and_close(int fd, std::string_view content) noexcept {
  const char* p = content.data();
  std::size_t left = content.size();
  int error = 0;
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      error = errno;
      break;
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0 && error == 0) error = errno;
  return error;
}

StagedFile::StagedFile(std::filesystem::path target, std::string_view content)
    : target_(std::move(target)) {
  // Held from before the temporary exists until it is renamed or removed.
  TerminationHold creating;
  const int fd = create_temporary(target_, temporary_);
  const int error = write_all_and_close(fd, content);
  if (error != 0) {
    ::unlink(temporary_.c_str());
    fail(target_, "cannot write the temporary file " + temporary_.string(), error);
  }
  pending_ = true;
  hold_acquire();  // released by commit() or the destructor
  held_ = true;
}

StagedFile::StagedFile(StagedFile&& other) noexcept
    : target_(std::move(other.target_)),
      temporary_(std::move(other.temporary_)),
      pending_(other.pending_),
      held_(other.held_) {
  other.pending_ = false;
  other.held_ = false;
}

StagedFile::~StagedFile() {
  if (pending_) ::unlink(temporary_.c_str());
  if (held_) hold_release();
}

void StagedFile::commit() {
  if (!pending_) return;
  const int renamed = std::rename(temporary_.c_str(), target_.c_str());
  const int error = errno;  // before unlink() or the hold's release can change it
  if (renamed != 0) ::unlink(temporary_.c_str());
  pending_ = false;
  if (held_) hold_release();
  held_ = false;
  if (renamed != 0) fail(target_, "cannot rename the temporary file into place", error);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  StagedFile file(path, content);
  file.commit();
}

}  // namespace hoclbf::io
