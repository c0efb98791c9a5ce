// Output folders replaced as one unit (include/hoclbf/io/output_folder.hpp).
#include "hoclbf/io/output_folder.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "hoclbf/io/atomic_file.hpp"

namespace hoclbf::io {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& dir, const std::string& what) {
  std::string msg = dir.string();
  msg += ": ";
  msg += what;
  throw std::runtime_error(msg);
}

[[noreturn]] void fail_errno(const fs::path& dir, const std::string& what, int error) {
  fail(dir, what + ": " + std::generic_category().message(error));
}

// The folder as an absolute, normal path without a trailing separator ("results/x/" and
// "results/./x" are results/x).
fs::path normal_folder(const fs::path& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  if (ec) fail(dir, "cannot resolve the output folder: " + ec.message());
  p = p.lexically_normal();
  if (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

bool owned(const std::string& name, const OutputKind& kind) {
  for (const std::string& e : kind.entries) {
    if (!e.empty() && e.back() == '*') {
      if (name.compare(0, e.size() - 1, e, 0, e.size() - 1) == 0) return true;
    } else if (name == e || name.rfind("." + e + ".tmp.", 0) == 0) {
      return true;
    }
  }
  return false;
}

std::string entry_list(const OutputKind& kind) {
  std::string s;
  for (const std::string& e : kind.entries) s += (s.empty() ? "" : ", ") + e;
  return s;
}

// A name beside `target` for a new folder ("<parent>/.<name>.<what>.<pid>.<n>").
fs::path sibling(const fs::path& target, const char* what, unsigned n) {
  std::string name = ".";
  name += target.filename().string();
  name += ".";
  name += what;
  name += ".";
  name += std::to_string(static_cast<long>(::getpid()));
  name += ".";
  name += std::to_string(n);
  return target.parent_path() / name;
}

// Makes a new folder beside `target` that did not exist before; returns its path.
fs::path make_sibling_folder(const fs::path& shown, const fs::path& target, const char* what) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0;; ++attempt) {
    fs::path p = sibling(target, what, counter++);
    if (::mkdir(p.c_str(), 0777) == 0) return p;
    const int error = errno;
    if (error != EEXIST || attempt >= 100)
      fail_errno(shown, "cannot create a folder beside the output folder (" + p.string() + ")",
                 error);
  }
}

void write_whole(const fs::path& shown, const fs::path& file, std::string_view content) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) fail_errno(shown, "cannot create " + file.string(), errno);
  const int error = write_all_and_close(fd, content);
  if (error != 0) fail_errno(shown, "cannot write " + file.string(), error);
}

// A relative file name of an output folder: parts separated by '/', none empty, "." or "..".
bool valid_relative(const std::string& name) {
  if (name.empty() || name.front() == '/') return false;
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find('/', start), name.size());
    const std::string_view part(name.data() + start, end - start);
    if (!output_name_error(part).empty()) return false;
    start = end + 1;
  }
  return true;
}

// Writes the files into `stage` (which exists and is empty).
void fill(const fs::path& shown, const fs::path& stage, const std::vector<OutputFile>& files) {
  for (const OutputFile& f : files) {
    if (!valid_relative(f.name))
      throw std::invalid_argument("write_output_folder: bad file name \"" + f.name + "\"");
    const fs::path file = stage / f.name;
    std::error_code ec;
    if (file.parent_path() != stage) {
      fs::create_directories(file.parent_path(), ec);
      if (ec) fail(shown, "cannot create " + file.parent_path().string() + ": " + ec.message());
    }
    write_whole(shown, file, f.content);
  }
}

// Moves `stage` to `target`, replacing an existing folder there; afterwards the old content
// (if any) is at the returned path, which the caller removes. Runs inside a TerminationHold.
fs::path swap_into_place(const fs::path& shown, const fs::path& stage, const fs::path& target) {
  if (::rename(stage.c_str(), target.c_str()) == 0) return {};  // no folder there, or an empty one
  int error = errno;
  if (error != EEXIST && error != ENOTEMPTY)
    fail_errno(shown, "cannot move the new output folder into place", error);
  if (::renameat2(AT_FDCWD, stage.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0)
    return stage;  // the old content now has the hidden name
  error = errno;
  if (error != EINVAL && error != ENOSYS && error != ENOTSUP)
    fail_errno(shown, "cannot move the new output folder into place", error);
  // No atomic exchange on this file system: two renames (no signal can come between them).
  const fs::path old = make_sibling_folder(shown, target, "old");
  ::rmdir(old.c_str());
  if (::rename(target.c_str(), old.c_str()) != 0)
    fail_errno(shown, "cannot move the old output folder aside", errno);
  if (::rename(stage.c_str(), target.c_str()) != 0) {
    error = errno;
    ::rename(old.c_str(), target.c_str());  // put the old folder back
    fail_errno(shown, "cannot move the new output folder into place", error);
  }
  return old;
}

}  // namespace

std::string output_name_error(std::string_view name) {
  if (name.empty()) return "must not be empty (it names the output folder)";
  if (name == "." || name == "..")
    return "must not be \".\" or \"..\" (it names the output folder)";
  if (name.size() > 255) return "must be at most 255 bytes long (it names the output folder)";
  for (const char c : name) {
    if (c == '/' || c == '\\')
      return std::string("must not contain '") + c + "' (it names the output folder)";
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return "must not contain a control character (it names the output folder)";
  }
  return "";
}

void check_output_folder(const fs::path& dir, const OutputKind& kind, bool force) {
  if (dir.empty()) throw std::runtime_error("the output folder must not be empty");
  const fs::path target = normal_folder(dir);
  if (target == target.root_path()) fail(dir, "the output folder must not be the root folder");
  std::error_code ec;
  const fs::path cwd = fs::weakly_canonical(fs::current_path(ec), ec);
  const fs::path canon = fs::weakly_canonical(target, ec);
  if (!ec && !cwd.empty()) {
    // The folder is replaced as a whole: never the folder the user works in or one above it.
    auto c = cwd.begin();
    auto t = canon.begin();
    while (t != canon.end() && c != cwd.end() && *t == *c) ++t, ++c;
    if (t == canon.end())
      fail(dir, "the output folder is the working folder or holds it; give a folder of its own");
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    const fs::path h = fs::weakly_canonical(fs::path(home), ec);
    if (!ec && h == canon)
      fail(dir, "the output folder is the home folder; give a folder of its own");
  }
  const fs::file_status st = fs::symlink_status(target, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) fail(dir, "exists and is not a folder");
    if (!force) {
      fs::directory_iterator it(target, ec);
      if (ec) fail(dir, "cannot list the output folder: " + ec.message());
      for (; it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (!owned(name, kind))
          fail(dir, "the output folder holds \"" + name + "\", which " + kind.command +
                        " does not write (it writes " + entry_list(kind) +
                        "); give a new or empty folder, or --force to replace the folder and "
                        "everything in it");
      }
      if (ec) fail(dir, "cannot list the output folder: " + ec.message());
    }
  }
  fs::create_directories(target.parent_path(), ec);
  if (ec) fail(dir, "cannot create the output folder: " + ec.message());
  // Probe: the new folder is made beside the target.
  TerminationHold hold;
  const fs::path probe = make_sibling_folder(dir, target, "tmp");
  ::rmdir(probe.c_str());
}

void write_output_folder(const fs::path& dir, const OutputKind& kind, bool force,
                         const std::vector<OutputFile>& files) {
  check_output_folder(dir, kind, force);
  const fs::path target = normal_folder(dir);
  TerminationHold hold;  // from the hidden folder's creation to its rename or removal
  const fs::path stage = make_sibling_folder(dir, target, "tmp");
  fs::path old;
  try {
    fill(dir, stage, files);
    old = swap_into_place(dir, stage, target);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(stage, ec);
    throw;
  }
  if (!old.empty()) {
    std::error_code ec;
    fs::remove_all(old, ec);
    if (ec)
      std::fprintf(stderr, "hoclbf: warning: %s: cannot remove the replaced folder %s: %s\n",
                   dir.string().c_str(), old.string().c_str(), ec.message().c_str());
  }
}

}  // namespace hoclbf::io
