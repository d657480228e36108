// Shared test helpers: tolerances, data lookup, dataset directory policy, running the CLI.
#ifndef ASAPP_TESTS_TESTING_TEST_UTIL_H_
#define ASAPP_TESTS_TESTING_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace asapp::testing {

/// EXPECT that |actual - expected| <= tol * max(1, |expected|).
void ExpectRelativeClose(double actual, double expected, double tol, const std::string& what = "");

/// Absolute path of a file in the repository's data/ directory.
std::string DataPath(const std::string& name);

/// Absolute path of the built `asapp` executable.
std::string CliPath();

/// A fresh empty directory under the system temp dir, named after the running test; removed when
/// the test program exits (ASAPP_KEEP_TEST_DIRS=1 keeps it).
std::string TempDir();

/// The directory named by ASAPP_DATASETS, if it is set and exists. When it is not available and
/// ASAPP_REQUIRE_DATASETS=1, records a test failure; otherwise the caller should GTEST_SKIP().
std::optional<std::string> DatasetDir();

/// Dataset file names known to the tests (the graphs of the ASAPP_DATASETS folder).
std::vector<std::string> DatasetNames();

/// Skips (or fails, under ASAPP_REQUIRE_DATASETS=1) the current test when datasets are absent.
#define ASAPP_DATASET_DIR_OR_SKIP(var)                                                            \
  const std::optional<std::string> var##_opt = ::asapp::testing::DatasetDir();                    \
  if (!var##_opt) {                                                                               \
    if (::asapp::testing::DatasetsRequired()) {                                                   \
      FAIL() << "ASAPP_REQUIRE_DATASETS=1 but ASAPP_DATASETS is unset or not a directory";       \
    }                                                                                             \
    GTEST_SKIP() << "benchmark graphs not available: set ASAPP_DATASETS to the dataset folder";  \
  }                                                                                               \
  const std::string var = *var##_opt

/// True when ASAPP_REQUIRE_DATASETS=1.
bool DatasetsRequired();

/// Result of running a command.
struct CommandResult {
  int exit_code = -1;       ///< Exit status (128+signal when killed by a signal).
  std::string out;          ///< Captured stdout.
  std::string err;          ///< Captured stderr.
};

/// Runs the asapp CLI with `args` (each one argument, no shell quoting needed).
CommandResult RunCli(const std::vector<std::string>& args);

/// The comma-separated fields of one CSV line (a trailing comma gives a last empty field).
std::vector<std::string> SplitCsvLine(const std::string& line);

/// Writes `contents` to a file in `dir` and returns its path.
std::string WriteFile(const std::string& dir, const std::string& name, const std::string& contents);

/// The rows of a CSV file with a header line, each as column -> value; EXPECTs that the file can
/// be read and that every row is as wide as the header.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path);

/// EXPECTs that `png` exists and that `scripts/plot_bench.py check` (run by /usr/bin/python3,
/// which must have matplotlib) finds pixels of every series' colour inside its axes, and that
/// every name in `series` is one of the plot's series.
void ExpectPlotSeries(const std::string& png, const std::vector<std::string>& series = {});

/// The whole file at `path` ("" when it cannot be read).
std::string ReadText(const std::string& path);

/// The lines of `text`, without their newlines.
std::vector<std::string> Lines(const std::string& text);

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_TESTING_TEST_UTIL_H_
