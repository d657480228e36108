#include "bench_common.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"
#include "asapp/common/logging.h"
#include "asapp/common/statistics.h"
#include "asapp/engine/executors.h"

#ifndef ASAPP_SOURCE_DIR_FOR_PLOTS
#define ASAPP_SOURCE_DIR_FOR_PLOTS ""
#endif

namespace asapp::cli {
namespace {

std::string Exact(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

}  // namespace

std::string BenchKindName(BenchKind kind) {
  switch (kind) {
    case BenchKind::kAsync:
      return "async";
    case BenchKind::kJacobi:
      return "jacobi";
    case BenchKind::kRbcd:
      return "rbcd";
  }
  return "unknown";
}

std::string DescribeRun(const BenchRun& run) {
  const SolveOptions& o = run.options;
  std::ostringstream s;
  s << run.name << ": "
    << (run.kind == BenchKind::kAsync ? "asynchronous (" + ExecutorName(run.options.executor) + " executor)"
                                      : BenchKindName(run.kind) + " (synchronous rounds)")
    << ", local " << LocalSolverName(o.local_solver);
  if (o.local_solver == LocalSolver::kTrustRegion) s << " (" << o.rtr_iterations << " RTR iterations per update)";
  s << ", step " << (o.step ? Fmt(*o.step) : std::string("auto")) << (o.precondition ? ", preconditioned" : ", no preconditioner")
    << ", rate " << Fmt(o.Rate()) << " Hz, comm-period " << Fmt(o.comm_period) << " s, latency " << Fmt(o.latency)
    << " s, init " << InitMethodName(o.init) << ", " << o.robots << " robots, rank " << o.rank << ", "
    << Fmt(o.time_limit) << " s";
  if (run.kind != BenchKind::kAsync) {
    SyncOptions sync = run.sync;
    s << "; round " << Fmt(SyncRoundSeconds(sync, o)) << " s, " << SyncUpdatesPerRound(sync, o)
      << " update(s) per active robot per round";
  }
  return s.str();
}

BenchOutcome RunBench(const PoseGraph& graph, const BenchRun& run) {
  BenchOutcome out;
  out.run = run;
  SolveOptions o = run.options;
  if (run.kind != BenchKind::kAsync || o.executor != ExecutorKind::kThreads) o.executor = ExecutorKind::kSim;
  o.progress_period = 10.0;
  const auto progress = [&](const SolveProgress& p) {
    std::ostringstream line;
    line << "  " << run.name << "  t=" << Fmt(p.time_s, "%6.1f") << " s  updates=" << p.updates
         << "  gradnorm=" << Fmt(p.gradnorm, "%.3e");
    if (o.f_star) line << "  gap=" << Fmt(p.lifted_cost - *o.f_star, "%.3e");
    BenchLog(line.str());
  };
  BenchLog("run " + DescribeRun(run));
  const auto start = std::chrono::steady_clock::now();
  if (run.kind == BenchKind::kAsync) {
    out.result = SolveInProcess(graph, o, nullptr, progress);
  } else {
    SyncOptions sync = run.sync;
    sync.scheme = run.kind == BenchKind::kJacobi ? SyncScheme::kJacobi : SyncScheme::kRbcd;
    out.result = SolveSynchronous(graph, o, sync, nullptr, progress);
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream done;
  done << "  " << run.name << " done: " << TerminationName(out.result.termination) << ", gradnorm "
       << Fmt(out.result.gradnorm, "%.3e");
  if (o.f_star) done << ", lifted gap " << Fmt(out.result.lifted_cost - *o.f_star, "%.3e");
  done << ", " << Fmt(out.wall_s, "%.1f") << " s wall";
  if (!out.result.message.empty()) done << " (" << out.result.message << ")";
  BenchLog(done.str());
  return out;
}

std::vector<BenchOutcome> RunBenchPlan(const PoseGraph& graph, const std::vector<BenchRun>& plan, int jobs) {
  return RunBenchPlan(std::vector<const PoseGraph*>(plan.size(), &graph), plan, jobs);
}

std::vector<BenchOutcome> RunBenchPlan(const std::vector<const PoseGraph*>& graphs, const std::vector<BenchRun>& plan,
                                       int jobs) {
  if (graphs.size() != plan.size()) throw std::invalid_argument("RunBenchPlan: one graph per run expected");
  std::vector<BenchOutcome> outcomes(plan.size());
  std::vector<std::size_t> sim_runs, wall_runs;
  for (std::size_t k = 0; k < plan.size(); ++k)
    (plan[k].kind == BenchKind::kAsync && plan[k].options.executor == ExecutorKind::kThreads ? wall_runs : sim_runs)
        .push_back(k);
  // Longest first, so the last worker does not run a big graph alone: cost ~ poses (an RBCD round
  // updates one robot once, about 1/100 of a Jacobi round or of the asynchronous team).
  auto cost = [&](std::size_t k) {
    return static_cast<double>(graphs[k]->num_poses()) * (plan[k].kind == BenchKind::kRbcd ? 0.05 : 1.0) *
           plan[k].options.time_limit;
  };
  std::stable_sort(sim_runs.begin(), sim_runs.end(), [&](std::size_t a, std::size_t b) { return cost(a) > cost(b); });
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::string first_error;
  auto run = [&](std::size_t k) {
    try {
      outcomes[k] = RunBench(*graphs[k], plan[k]);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (first_error.empty()) first_error = plan[k].name + ": " + e.what();
    }
  };
  auto worker = [&] {
    for (std::size_t t; (t = next.fetch_add(1)) < sim_runs.size();) run(sim_runs[t]);
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::max(1, jobs); ++j) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  for (std::size_t k : wall_runs) run(k);
  if (!first_error.empty()) throw std::runtime_error(first_error);
  return outcomes;
}

BenchOutcome MedianOverSeeds(const std::vector<BenchOutcome>& runs) {
  if (runs.empty()) throw std::invalid_argument("MedianOverSeeds: no runs");
  BenchOutcome m = runs.front();
  if (runs.size() == 1) return m;
  for (TraceSample& s : m.result.trace) {
    std::vector<double> cost, grad, updates;
    for (const BenchOutcome& r : runs) {
      const TraceSample* x = SampleAt(r.result, s.time_s);
      if (x == nullptr) continue;
      cost.push_back(x->lifted_cost);
      grad.push_back(x->gradnorm);
      updates.push_back(static_cast<double>(x->updates));
    }
    s.lifted_cost = Median(cost);
    s.gradnorm = Median(grad);
    s.updates = static_cast<std::uint64_t>(Median(updates));
  }
  std::vector<double> cost, lifted, grad, wall;
  for (const BenchOutcome& r : runs) {
    cost.push_back(r.result.cost);
    lifted.push_back(r.result.lifted_cost);
    grad.push_back(r.result.gradnorm);
    wall.push_back(r.wall_s);
  }
  m.result.cost = Median(cost);
  m.result.lifted_cost = Median(lifted);
  m.result.gradnorm = Median(grad);
  m.wall_s = Median(wall);
  return m;
}

std::string BenchTracesCsv(const std::vector<BenchOutcome>& outcomes, std::optional<double> f_star) {
  std::ostringstream csv;
  csv << "run,kind,time_s,updates,lifted_cost,gradnorm,lifted_gap\n";
  for (const BenchOutcome& o : outcomes)
    for (const TraceSample& s : o.result.trace)
      csv << o.run.name << ',' << BenchKindName(o.run.kind) << ',' << Exact(s.time_s) << ',' << s.updates << ','
          << Exact(s.lifted_cost) << ',' << Exact(s.gradnorm) << ',' << (f_star ? Exact(s.lifted_cost - *f_star) : "")
          << '\n';
  return csv.str();
}

const TraceSample* SampleAt(const SolveResult& result, double t) {
  if (result.trace.empty()) return nullptr;
  const TraceSample* best = &result.trace.front();
  for (const TraceSample& s : result.trace)
    if (s.time_s <= t + 1e-9) best = &s;
  return best;
}

void WriteMapFiles(const std::string& dir, const std::string& stem, const PoseGraph& graph, const Partition& partition,
                   const Poses& poses) {
  std::ostringstream p, e;
  p << "robot,x,y,z\n";
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Vector& t = poses[k].t;
    p << partition.robot_of_pose[k] << ',' << Exact(t(0)) << ',' << Exact(t(1)) << ',' << (t.size() > 2 ? Exact(t(2)) : "0")
      << '\n';
  }
  e << "i,j,inter\n";
  for (const auto& m : graph.measurements())
    e << m.i << ',' << m.j << ',' << (partition.robot_of_pose[m.i] != partition.robot_of_pose[m.j] ? 1 : 0) << '\n';
  WriteBenchFile(dir, stem + "_poses.csv", p.str());
  WriteBenchFile(dir, stem + "_edges.csv", e.str());
}

std::string RunPlotScript(const std::vector<std::string>& args) {
  std::string script = Env("ASAPP_PLOT_SCRIPT");
  if (script.empty()) script = std::string(ASAPP_SOURCE_DIR_FOR_PLOTS) + "/scripts/plot_bench.py";
  std::string python = Env("ASAPP_PLOT_PYTHON");
  if (python.empty()) python = "/usr/bin/python3";
  if (!std::filesystem::exists(script)) return "plot script " + script + " not found (set ASAPP_PLOT_SCRIPT)";
  if (access(python.c_str(), X_OK) != 0) return python + " not found (set ASAPP_PLOT_PYTHON)";
  const pid_t pid = fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    std::vector<std::string> all = {python, script};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(python.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  return python + " " + script + " failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
         "; is python3-matplotlib installed? scripts/install-deps.sh)";
}

std::string ResolveDatasetsDir(const std::string& flag) {
  const std::string dir = flag.empty() ? Env("ASAPP_DATASETS") : flag;
  if (dir.empty())
    throw InvalidInput("no benchmark graph directory: pass --datasets DIR or set ASAPP_DATASETS to the folder "
                       "holding CSAIL.g2o, input_INTEL_g2o.g2o, parking-garage.g2o, sphere2500.g2o");
  if (!std::filesystem::is_directory(dir))
    throw InvalidInput("benchmark graph directory '" + dir + "' (" + (flag.empty() ? "ASAPP_DATASETS" : "--datasets") +
                       ") is not a directory");
  return dir;
}

int ChildOutcome::ExitCode() const { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

ChildOutcome RunChildProcess(const std::vector<std::string>& args, const std::string& log, double kill_after_s) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  ChildOutcome out;
  struct rusage usage {};
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  // Without a deadline one blocking wait; with one, poll every 20 ms and kill the child at it.
  const int flags = std::isfinite(kill_after_s) ? WNOHANG : 0;
  for (;;) {
    const pid_t done = wait4(pid, &out.status, flags, &usage);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) throw std::runtime_error("wait4 failed");
    if (done == 0 && !out.killed && elapsed() >= kill_after_s) {
      kill(pid, SIGKILL);
      out.killed = true;
    }
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  out.wall_s = elapsed();
  out.rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
  return out;
}

std::string SelfExecutable() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the asapp executable (/proc/self/exe): " + ec.message());
  return self.string();
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string MachineDescription() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  struct utsname u {};
  uname(&u);
  std::ostringstream s;
  s << cpu << ", " << std::thread::hardware_concurrency() << " logical cores visible, " << u.sysname << ' ' << u.release
    << ' ' << u.machine << ", compiler "
#if defined(__clang__)
    << "clang " << __clang_version__;
#elif defined(__GNUC__)
    << "gcc " << __VERSION__;
#else
    << "unknown";
#endif
  return s.str();
}

void BenchLog(const std::string& line) {
  if (GetLogLevel() != LogLevel::kSilent) std::cerr << "[bench] " << line << std::endl;
}

std::string Fmt(double value, const char* format) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

std::string WriteBenchFile(const std::string& dir, const std::string& name, const std::string& text) {
  CreateDirectories(dir);
  const std::string path = dir + "/" + name;
  WriteFileAtomically(path, text);
  return path;
}

}  // namespace asapp::cli
