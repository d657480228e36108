// One run's output files committed as a set (docs/INTERFACES.md "Outputs as one set"): the files
// are staged in a hidden directory inside the output directory and renamed into place, the
// summary last; the summary names the run (`run_id`) and lists every file of the set with its
// size and hash (`files`). A summary present in DIR is therefore the commit point: a file it does
// not list, or whose size or hash differs, is not this run's.
#ifndef ASAPP_APPS_OUTPUT_SET_H_
#define ASAPP_APPS_OUTPUT_SET_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace asapp::cli {

/// A fresh run id: UTC time and 32 random bits, e.g. 20240131T120501Z-3f9a0c11.
std::string NewRunId();

/// 64-bit FNV-1a of `bytes` as 16 lowercase hex digits (the `fnv1a64` of a listed file).
std::string Fnv1a64Hex(const std::string& bytes);

/// The output files of one run, written by Commit.
class OutputSet {
 public:
  /// `dir`: the output directory (created by Commit); `summary_name`: the file written last.
  explicit OutputSet(std::string dir, std::string summary_name = "summary.json");

  /// This run's id (drawn at construction).
  const std::string& run_id() const { return run_id_; }
  /// The comment line that names the run in formats that allow comments (g2o): "# asapp run_id ID\n".
  std::string CommentLine() const { return "# asapp run_id " + run_id_ + "\n"; }

  /// Adds file `name` (a plain file name inside dir) with `contents`.
  void Add(const std::string& name, std::string contents);

  /// Writes the set: stages every file, removes the previous summary, renames the files into
  /// place, then the summary with `run_id` and `files` ({name: {bytes, fnv1a64}}) added to
  /// `summary` (so what the caller prints is what was written). Files the previous summary
  /// listed that this set lacks are removed afterwards. Throws InvalidInput on I/O errors.
  void Commit(nlohmann::json* summary);

 private:
  std::string dir_;
  std::string summary_name_;
  std::string run_id_;
  std::vector<std::pair<std::string, std::string>> files_;  // name, contents
};

}  // namespace asapp::cli

#endif  // ASAPP_APPS_OUTPUT_SET_H_
