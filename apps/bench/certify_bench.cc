// asapp_certify_bench: timing of the certifying solver (`asapp certify`) on the benchmark graphs.
//
//   asapp_certify_bench [--datasets DIR] [--runs N] [--graph FILE.g2o ...]
//
// For each graph (default: every graph of DIR/README.md's table that exists in DIR) it runs N times
// (default 5) in a child process and prints the median seconds of each stage (parse, build, init,
// optimise, verify, round), the total without parse (SE-Sync's timings exclude file parsing), the
// SE-Sync single-thread time of DIR/README.md, their ratio, the child's peak RSS (getrusage), and
// whether f* is certified and within 1e-6 relative of the README's value (plus the README's
// 6-decimal rounding, 5e-7 absolute). Runs with OMP_NUM_THREADS=1 (it re-executes itself to set it).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/common/statistics.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"

namespace {

namespace fs = std::filesystem;
using asapp::Median;

const char* const kStages[] = {"parse", "build", "init", "optimise", "verify", "round"};

// SE-Sync single-thread seconds, excluding parsing, from the benchmark folder's README (ASAPP_DATASETS; "Conventions
// behind f*"): only these five graphs were timed there.
const std::map<std::string, double>& SeSyncSeconds() {
  static const std::map<std::string, double> times = {{"CSAIL.g2o", 0.015},
                                                      {"input_INTEL_g2o.g2o", 0.020},
                                                      {"parking-garage.g2o", 0.48},
                                                      {"sphere2500.g2o", 0.74},
                                                      {"city10000.g2o", 1.2}};
  return times;
}

// f* per file from the README's table: `| file | d | poses | edges | f* | ... |`.
std::vector<std::pair<std::string, double>> ReadmeFStar(const std::string& dir) {
  std::vector<std::pair<std::string, double>> rows;
  std::ifstream in(dir + "/README.md");
  for (std::string line; std::getline(in, line);) {
    if (line.size() < 2 || line[0] != '|') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    for (std::string cell; std::getline(ss, cell, '|');) {
      cell.erase(0, cell.find_first_not_of(' '));
      cell.erase(cell.find_last_not_of(' ') + 1);
      cells.push_back(cell);
    }
    if (cells.size() < 5 || cells[0].find(".g2o") == std::string::npos) continue;
    char* end = nullptr;
    const double f = std::strtod(cells[4].c_str(), &end);
    if (end != cells[4].c_str()) rows.emplace_back(cells[0], f);
  }
  return rows;
}


struct GraphResult {
  std::map<std::string, double> stage;  // medians
  double total = 0.0;                   // median of the run totals without parse
  bool certified = true;                // every run certified
  double f_star = 0.0;
  int final_rank = 0;
  std::size_t poses = 0, edges = 0;
};

// Runs the solver `runs` times on `path` (in this process) and returns the medians.
GraphResult Measure(const std::string& path, int runs) {
  using Clock = std::chrono::steady_clock;
  std::map<std::string, std::vector<double>> samples;
  std::vector<double> totals;
  GraphResult result;
  for (int run = 0; run < runs; ++run) {
    const Clock::time_point start = Clock::now();
    const asapp::PoseGraph graph = asapp::ReadG2o(path);
    const double parse = std::chrono::duration<double>(Clock::now() - start).count();
    const asapp::CertifySummary s = asapp::SolveCertified(graph, asapp::CertifyOptions{});
    samples["parse"].push_back(parse);
    double total = 0.0;
    for (const auto& [name, seconds] : s.stages) {
      samples[name].push_back(seconds);
      total += seconds;
    }
    totals.push_back(total);
    result.certified = result.certified && s.certified;
    result.f_star = s.f_star;
    result.final_rank = s.final_rank;
    result.poses = s.num_poses;
    result.edges = s.num_measurements;
  }
  for (const auto& [name, values] : samples) result.stage[name] = Median(values);
  result.total = Median(totals);
  return result;
}

// Runs Measure in a child process (so that its peak RSS is the graph's own) and prints one row.
bool RunGraph(const std::string& dir, const std::string& file, double readme_f, int runs, bool* all_ok) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    int status = 0;
    std::ostringstream os;
    try {
      const GraphResult r = Measure(dir + "/" + file, runs);
      os << std::setprecision(17) << r.total << " " << r.certified << " " << r.f_star << " " << r.final_rank << " "
         << r.poses << " " << r.edges;
      for (const char* name : kStages) os << " " << (r.stage.count(name) ? r.stage.at(name) : 0.0);
    } catch (const std::exception& e) {
      std::cerr << file << ": " << e.what() << std::endl;
      status = 2;
    }
    const std::string text = os.str();
    if (write(fds[1], text.data(), text.size()) < 0) status = 3;
    close(fds[1]);
    _exit(status);
  }
  close(fds[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t got; (got = read(fds[0], buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(got));
  close(fds[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cout << std::left << std::setw(22) << file << " failed" << std::endl;
    *all_ok = false;
    return false;
  }
  std::istringstream is(text);
  double total = 0.0, f_star = 0.0;
  bool certified = false;
  int rank = 0;
  std::size_t poses = 0, edges = 0;
  is >> total >> certified >> f_star >> rank >> poses >> edges;
  std::vector<double> stage(std::size(kStages));
  for (double& v : stage) is >> v;
  const double rel = std::isnan(readme_f) ? NAN : std::abs(f_star - readme_f) / std::max(1.0, std::abs(readme_f));
  const bool f_ok = std::isnan(readme_f) || std::abs(f_star - readme_f) <= 1e-6 * std::max(1.0, std::abs(readme_f)) + 5e-7;
  const auto it = SeSyncSeconds().find(file);
  std::cout << std::left << std::setw(22) << file << std::right << std::setw(6) << poses << std::setw(7) << edges;
  std::cout << std::fixed << std::setprecision(4);
  for (double v : stage) std::cout << std::setw(9) << v;
  std::cout << std::setw(9) << total;
  if (it != SeSyncSeconds().end()) {
    std::cout << std::setw(8) << std::setprecision(3) << it->second << std::setw(7) << std::setprecision(2)
              << total / it->second;
  } else {
    std::cout << std::setw(8) << "-" << std::setw(7) << "-";
  }
  std::cout << std::setw(8) << std::setprecision(0) << static_cast<double>(usage.ru_maxrss) / 1024.0 << "M"
            << std::setw(5) << rank << (certified ? "  yes" : "   NO") << std::setprecision(9) << std::setw(16) << f_star;
  std::cout << std::scientific << std::setprecision(1) << std::setw(10) << rel << (f_ok ? "" : " (off)")
            << std::defaultfloat << std::endl;
  *all_ok = *all_ok && certified && f_ok;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // CHOLMOD pulls in OpenMP, which reads OMP_NUM_THREADS when it loads: set it and start again.
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    setenv("OMP_NUM_THREADS", "1", 1);
    execv("/proc/self/exe", argv);
  }
  std::string dir = std::getenv("ASAPP_DATASETS") ? std::getenv("ASAPP_DATASETS") : "";
  int runs = 5;
  std::vector<std::string> only;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--datasets" && i + 1 < argc) {
      dir = argv[++i];
    } else if (arg == "--runs" && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else if (arg == "--graph" && i + 1 < argc) {
      only.push_back(argv[++i]);
    } else {
      std::cerr << "usage: asapp_certify_bench [--datasets DIR] [--runs N] [--graph FILE.g2o ...]\n"
                   "  DIR defaults to $ASAPP_DATASETS; N >= 1 (default 5)."
                << std::endl;
      return 2;
    }
  }
  if (dir.empty() || !fs::is_directory(dir) || runs < 1) {
    std::cerr << "asapp_certify_bench: give --datasets DIR (or set ASAPP_DATASETS) and --runs N >= 1" << std::endl;
    return 2;
  }
  std::vector<std::pair<std::string, double>> graphs = ReadmeFStar(dir);
  if (!only.empty()) {
    std::vector<std::pair<std::string, double>> chosen;
    for (const std::string& name : only) {
      const auto it = std::find_if(graphs.begin(), graphs.end(), [&](const auto& g) { return g.first == name; });
      chosen.emplace_back(name, it != graphs.end() ? it->second : NAN);
    }
    graphs = chosen;
  }
  std::cout << "asapp certify benchmark: " << dir << ", median of " << runs << " runs, OMP_NUM_THREADS="
            << std::getenv("OMP_NUM_THREADS") << "\n"
            << "seconds per stage; total excludes parse (as SE-Sync's times do); ratio = total / SE-Sync\n";
  std::cout << std::left << std::setw(22) << "graph" << std::right << std::setw(6) << "n" << std::setw(7) << "m";
  for (const char* name : kStages) std::cout << std::setw(9) << name;
  std::cout << std::setw(9) << "total" << std::setw(8) << "SE-Sync" << std::setw(7) << "ratio" << std::setw(9)
            << "peakRSS" << std::setw(5) << "rank" << std::setw(5) << "cert" << std::setw(16) << "f*" << std::setw(10)
            << "rel.err" << std::endl;
  bool all_ok = true;
  for (const auto& [file, f] : graphs) {
    if (!fs::exists(dir + "/" + file)) {
      std::cout << std::left << std::setw(22) << file << " missing" << std::endl;
      continue;
    }
    RunGraph(dir, file, f, runs, &all_ok);
  }
  return all_ok ? 0 : 1;
}
