// asapp_speed_bench: how fast the team converges without added delay (the engine issue's speed
// target): threads executor, one thread per robot, --rate 0, publication after every update.
//
//   asapp_speed_bench [--datasets DIR] [--runs N] [--robots 5] [--init chordal|spanning-tree]
//                     [--step S] [--time-limit S] [--graph FILE.g2o ...]
//
// Per graph (default: CSAIL and sphere2500 from DIR, or $ASAPP_DATASETS) it runs N solves
// (default 5) and prints the median over runs of: the time from the first update until the
// global gradnorm (sampled every 10 ms by the monitor thread) first falls to 1e-1, 1e-2, 1e-3;
// the initialisation and factorisation seconds (not included in those times); the achieved
// updates per second per robot and the wall microseconds per update per robot. Runs with
// OMP_NUM_THREADS=1. The machine's load is printed: the timings are only as quiet as it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "asapp/engine/executors.h"
#include "asapp/common/statistics.h"
#include "asapp/graph/g2o_io.h"

namespace {

using asapp::Median;

constexpr double kThresholds[] = {1e-1, 1e-2, 1e-3};


std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a;
  in >> a;
  return a.empty() ? "?" : a;
}

struct Args {
  std::string datasets;
  int runs = 5;
  int robots = 5;
  std::string init = "chordal";
  std::optional<double> step;
  double time_limit = 10.0;
  std::vector<std::string> graphs;
};

[[noreturn]] void Usage(const char* why) {
  std::cerr << "asapp_speed_bench: " << why
            << "\nusage: asapp_speed_bench [--datasets DIR] [--runs N] [--robots N] [--init chordal|spanning-tree]"
               " [--step S] [--time-limit S] [--graph FILE.g2o ...]\n";
  std::exit(2);
}

Args Parse(int argc, char** argv) {
  Args a;
  if (const char* env = std::getenv("ASAPP_DATASETS")) a.datasets = env;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(("missing value after " + flag).c_str());
      return argv[++i];
    };
    if (flag == "--datasets") {
      a.datasets = value();
    } else if (flag == "--runs") {
      a.runs = std::atoi(value().c_str());
    } else if (flag == "--robots") {
      a.robots = std::atoi(value().c_str());
    } else if (flag == "--init") {
      a.init = value();
    } else if (flag == "--step") {
      a.step = std::atof(value().c_str());
    } else if (flag == "--time-limit") {
      a.time_limit = std::atof(value().c_str());
    } else if (flag == "--graph") {
      a.graphs.push_back(value());
    } else if (flag == "--help" || flag == "-h") {
      Usage("timing of the threads executor to gradnorm 1e-1/1e-2/1e-3");
    } else {
      Usage(("unknown argument '" + flag + "'").c_str());
    }
  }
  if (a.runs < 1 || a.robots < 1 || !(a.time_limit > 0)) Usage("--runs, --robots and --time-limit must be positive");
  if (a.graphs.empty()) {
    if (a.datasets.empty()) Usage("no graphs: give --graph FILE or --datasets DIR (or set ASAPP_DATASETS)");
    for (const char* name : {"CSAIL.g2o", "sphere2500.g2o"}) a.graphs.push_back(a.datasets + "/" + name);
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_NUM_THREADS", "1", 1);
  const Args args = Parse(argc, argv);
  const auto init = asapp::ParseInitMethod(args.init);
  if (!init) Usage("--init must be chordal, spanning-tree or odometry");
  std::printf("threads executor, %d robots, --rate 0, comm-period 0, init %s, step %s, %d runs, load %s\n",
              args.robots, args.init.c_str(), args.step ? std::to_string(*args.step).c_str() : "auto", args.runs,
              LoadAverage().c_str());
  std::printf("%-18s %9s %9s %9s %8s %8s %11s %9s %9s\n", "graph", "t(1e-1)", "t(1e-2)", "t(1e-3)", "init_s",
              "factor_s", "upd/s/robot", "us/update", "final_g");
  for (const std::string& path : args.graphs) {
    if (!std::filesystem::exists(path)) {
      std::printf("%-18s missing (%s)\n", std::filesystem::path(path).filename().c_str(), path.c_str());
      continue;
    }
    const asapp::PoseGraph graph = asapp::ReadG2o(path);
    std::vector<std::vector<double>> reach(std::size(kThresholds));
    std::vector<double> init_s, factor_s, rate, final_g;
    int missed[std::size(kThresholds)] = {0, 0, 0};
    for (int run = 0; run < args.runs; ++run) {
      asapp::SolveOptions o;
      o.executor = asapp::ExecutorKind::kThreads;
      o.robots = args.robots;
      o.rate_hz = 0.0;
      o.init = *init;
      o.step = args.step;
      o.grad_tol = 1e-4;
      o.time_limit = args.time_limit;
      o.trace_period = 0.01;
      o.progress_period = 0.0;
      o.seed = static_cast<std::uint64_t>(run + 1);
      const asapp::SolveResult r = asapp::SolveInProcess(graph, o, nullptr);
      if (r.termination == asapp::TerminationReason::kFailed) {
        std::printf("%-18s run %d failed: %s\n", std::filesystem::path(path).filename().c_str(), run, r.message.c_str());
        continue;
      }
      for (std::size_t t = 0; t < std::size(kThresholds); ++t) {
        const auto hit = std::find_if(r.trace.begin(), r.trace.end(),
                                      [&](const asapp::TraceSample& s) { return s.gradnorm <= kThresholds[t]; });
        if (hit == r.trace.end()) {
          ++missed[t];
          reach[t].push_back(INFINITY);  // counts against the median
        } else {
          reach[t].push_back(hit->time_s);
        }
      }
      init_s.push_back(r.seconds_init);
      factor_s.push_back(r.seconds_factorize);
      rate.push_back(r.rate_hz);
      final_g.push_back(r.gradnorm);
    }
    const double upd = Median(rate);
    std::printf("%-18s %9.3f %9.3f %9.3f %8.3f %8.3f %11.0f %9.1f %9.2e\n",
                std::filesystem::path(path).filename().c_str(), Median(reach[0]), Median(reach[1]), Median(reach[2]),
                Median(init_s), Median(factor_s), upd, 1e6 / upd, Median(final_g));
    for (std::size_t t = 0; t < std::size(kThresholds); ++t)
      if (missed[t] > 0) std::printf("    %d of %d runs never reached %.0e within %.1f s\n", missed[t], args.runs, kThresholds[t], args.time_limit);
  }
  std::printf("load after: %s\n", LoadAverage().c_str());
  return 0;
}
