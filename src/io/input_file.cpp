// Bounded reading of input files (include/hoclbf/io/input_file.hpp).
#include "hoclbf/io/input_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

namespace hoclbf::io {

namespace {
// "16 MiB (16777216 bytes)", or "65536 bytes" for a limit that is no whole MiB.
std::string limit_text(std::size_t bytes) {
  const std::string exact = std::to_string(bytes) + " bytes";
  if (bytes == 0 || (bytes & ((std::size_t{1} << 20) - 1)) != 0) return exact;
  return std::to_string(bytes >> 20) + " MiB (" + exact + ")";
}
}  // namespace

std::string read_input_file(const std::filesystem::path& path, std::string_view kind,
                            std::size_t max_bytes) {
  const std::string name = path.string();
  const auto too_large = [&] {
    return InputFileError(name + ": the file is larger than the limit of " + std::string(kind) +
                          " files, " + limit_text(max_bytes));
  };
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_directory(status))
    throw InputFileError(name + ": cannot read the " + std::string(kind) +
                         " file: it is a directory");
  if (!ec && std::filesystem::is_regular_file(status)) {
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > max_bytes) throw too_large();
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw InputFileError(name + ": cannot open the " + std::string(kind) + " file" +
                         (err != 0 ? std::string(" (") + std::strerror(err) + ")" : ""));
  }
  // Read in chunks up to one byte past the limit: a device or a pipe has no size to check.
  std::string text;
  constexpr std::size_t kChunk = std::size_t{1} << 16;
  while (in) {
    const std::size_t old = text.size();
    const std::size_t want = std::min(kChunk, max_bytes + 1 - old);
    text.resize(old + want);
    in.read(text.data() + old, static_cast<std::streamsize>(want));
    text.resize(old + static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) throw too_large();
  }
  if (in.bad())
    throw InputFileError(name + ": cannot read the " + std::string(kind) + " file (read error)");
  return text;
}

}  // namespace hoclbf::io
