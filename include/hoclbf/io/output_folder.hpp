// hoclbf::io — output folders that are replaced as one unit and never mix two runs' files
// (docs/simulation.md §Output folders).
//
// A command that fills a folder owns it: `hoclbf run` writes run.csv + summary.json, `hoclbf scvx`
// nodes.csv, trajectory.csv + summary.json, a campaign campaign.csv, summary.json and runs/.
//
//  - check_output_folder(), called before the work that fills the folder, refuses a path that
//    is not a folder, "/", the home folder, a folder that is (or holds) the working folder,
//    and, unless `force`, a folder holding an entry the command does not write (another
//    command's outputs, a file of the user's, a sub-folder). It creates the parent folders and
//    probes that a folder can be made beside the target, so a long run does not end in an
//    unwritable place.
//  - write_output_folder() writes every file into a new hidden folder beside the target
//    (".<name>.tmp.<pid>.<n>") and moves it into place with one rename: renameat2's
//    RENAME_EXCHANGE swaps it with an existing folder atomically (on a file system without it,
//    two renames inside a TerminationHold), then the old folder is removed. A reader sees the
//    old folder or the new one, never a mix; an error or a SIGINT/SIGTERM leaves the old folder
//    as it was and no hidden folder behind (signals are held while the hidden folder exists,
//    atomic_file.hpp).
//  - `force` replaces the folder whatever it holds: everything in it is removed.
//
// Usage:
//   const hoclbf::io::OutputKind kind{"hoclbf run", {"run.csv", "summary.json"}};
//   hoclbf::io::check_output_folder("results/x", kind, force);         // before the run
//   ...
//   hoclbf::io::write_output_folder("results/x", kind, force,
//                                   {{"run.csv", csv}, {"summary.json", json}});
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hoclbf::io {

/// The entries a command writes at the top of its output folder. A name ending in '*' matches
/// every name with that prefix ("campaign_*" for the campaign's figures). A hidden temporary of
/// one of them (".run.csv.tmp.…", left by a killed writer) counts as the command's too.
struct OutputKind {
  std::string command;               ///< names the owner in messages, e.g. "hoclbf run"
  std::vector<std::string> entries;  ///< e.g. {"run.csv", "summary.json"}
};

/// One file of an output folder: `name` relative to the folder, '/' separating sub-folders
/// (no "." or ".." parts); `content` must outlive the write_output_folder call.
struct OutputFile {
  std::string name;
  std::string_view content;
};

/// Checks `dir` before the work that will fill it (see above). Throws std::runtime_error naming
/// the folder, and the first foreign entry when it refuses one.
void check_output_folder(const std::filesystem::path& dir, const OutputKind& kind, bool force);

/// Checks `dir` again (check_output_folder), writes `files` into a new folder beside it and
/// moves that folder into place, replacing the old one. Throws std::runtime_error naming the
/// folder and the system's reason; the old folder is then unchanged.
void write_output_folder(const std::filesystem::path& dir, const OutputKind& kind, bool force,
                         const std::vector<OutputFile>& files);

/// "" when `name` can name an output folder under an output root: one plain path component
/// (not empty, not "." or "..", no '/', '\\' or control character, at most 255 bytes). Else
/// the reason, e.g. "must not contain '/' (it names the output folder)".
std::string output_name_error(std::string_view name);

}  // namespace hoclbf::io
