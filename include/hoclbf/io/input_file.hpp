// hoclbf::io — reading an input file whole, with a size limit
//
// Every file hoclbf reads (scenario, SCvx scenario, campaign, conic problem JSON) goes through
// read_input_file: a file larger than its kind's limit is refused before it is parsed, and the
// read stops one byte past the limit, so an endless stream (/dev/zero, a FIFO) costs at most the
// limit in memory. Messages name the file and the limit:
//   "big.toml: the file is larger than the limit of scenario files, 16 MiB (16777216 bytes)"
//
// Usage:
//   std::string text = hoclbf::io::read_input_file(path, "scenario", io::kMaxTomlFileBytes);
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hoclbf::io {

/// An input file that cannot be opened, read, or is too large; what() starts with the file name.
class InputFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Largest TOML file (scenario, SCvx scenario, campaign): hand-written files are a few KB.
inline constexpr std::size_t kMaxTomlFileBytes = std::size_t{16} << 20;
/// Largest conic problem file (JSON): a program of about a million nonzeros fits.
inline constexpr std::size_t kMaxProblemFileBytes = std::size_t{256} << 20;

/// The whole content of `path`, at most `max_bytes` of it. `kind` names the file in messages
/// ("scenario", "campaign", "problem"). Throws InputFileError naming the file and the reason
/// (cannot open, a directory, a read error, larger than the limit).
std::string read_input_file(const std::filesystem::path& path, std::string_view kind,
                            std::size_t max_bytes);

}  // namespace hoclbf::io
