#include "testing/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace asapp::testing {
namespace fs = std::filesystem;

void ExpectRelativeClose(double actual, double expected, double tol, const std::string& what) {
  const double scale = std::max(1.0, std::abs(expected));
  EXPECT_LE(std::abs(actual - expected), tol * scale)
      << what << ": actual " << actual << " expected " << expected << " (rel tol " << tol << ")";
}

std::string DataPath(const std::string& name) { return std::string(ASAPP_SOURCE_DIR) + "/data/" + name; }

std::string CliPath() { return ASAPP_CLI_PATH; }

namespace {

/// Directories made by TempDir(), removed when the test program exits (set
/// ASAPP_KEEP_TEST_DIRS=1 to keep them for debugging).
std::vector<fs::path>& TempDirs() {
  static std::vector<fs::path> dirs;
  return dirs;
}

void RemoveTempDirs() {
  const char* keep = std::getenv("ASAPP_KEEP_TEST_DIRS");
  if (keep != nullptr && std::string(keep) == "1") return;
  std::error_code ec;
  for (const fs::path& p : TempDirs()) fs::remove_all(p, ec);
}

}  // namespace

std::string TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "asapp_test";
  if (info != nullptr) name += std::string("_") + info->test_suite_name() + "_" + info->name();
  std::replace(name.begin(), name.end(), '/', '_');
  const fs::path dir = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (TempDirs().empty()) std::atexit(RemoveTempDirs);
  TempDirs().push_back(dir);
  return dir.string();
}

bool DatasetsRequired() {
  const char* req = std::getenv("ASAPP_REQUIRE_DATASETS");
  return req != nullptr && std::string(req) == "1";
}

std::optional<std::string> DatasetDir() {
  const char* dir = std::getenv("ASAPP_DATASETS");
  if (dir == nullptr || std::string(dir).empty() || !fs::is_directory(dir)) return std::nullopt;
  return fs::absolute(dir).string();
}

std::vector<std::string> DatasetNames() {
  return {"CSAIL.g2o",      "input_INTEL_g2o.g2o", "intel.g2o",          "manhattan.g2o", "kitti_00.g2o",
          "city10000.g2o",  "tinyGrid3D.g2o",      "smallGrid3D.g2o",    "parking-garage.g2o",
          "sphere2500.g2o"};
}

namespace {

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

CommandResult RunCli(const std::vector<std::string>& args) {
  const fs::path dir = fs::temp_directory_path();
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(std::rand());
  const fs::path out_path = dir / ("asapp_cli_out_" + tag), err_path = dir / ("asapp_cli_err_" + tag);
  CommandResult result;
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<std::string> all{CliPath()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (!std::freopen(out_path.c_str(), "w", stdout) || !std::freopen(err_path.c_str(), "w", stderr)) _exit(127);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = ReadAll(out_path);
  result.err = ReadAll(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return result;
}

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& contents) {
  const fs::path p = fs::path(dir) / name;
  std::ofstream out(p);
  out << contents;
  return p.string();
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsvLine(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = SplitCsvLine(line);
    EXPECT_EQ(f.size(), header.size()) << path << ": " << line;
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < f.size(); ++k) row[header[k]] = f[k];
    rows.push_back(row);
  }
  return rows;
}

void ExpectPlotSeries(const std::string& png, const std::vector<std::string>& series) {
  ASSERT_TRUE(fs::exists(png)) << png;
  const std::string cmd = "/usr/bin/python3 " + std::string(ASAPP_SOURCE_DIR) + "/scripts/plot_bench.py check '" + png +
                          "' > '" + png + ".check' 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string log = ReadText(png + ".check");
  EXPECT_EQ(status, 0) << png << ":\n" << log;
  const std::string meta = ReadText(png + ".json");
  for (const std::string& name : series) EXPECT_NE(meta.find('"' + name + '"'), std::string::npos) << png << ": no series " << name;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace asapp::testing
