// Shared pieces of `asapp bench fig2|fig3|table1`: one run of an experiment (asynchronous on the
// sim or threads executor, or a synchronous baseline), trace CSVs, map files, the plot script, machine facts.
#ifndef ASAPP_APPS_BENCH_COMMON_H_
#define ASAPP_APPS_BENCH_COMMON_H_

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/engine/sync_executors.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/pose_graph.h"

namespace asapp::cli {

/// Flags every bench subcommand has.
struct BenchCommonOptions {
  std::string out;          ///< --out DIR
  bool quick = false;       ///< --quick: reduced size (tests)
  bool no_plots = false;    ///< --no-plots
};

/// What schedules a bench run.
enum class BenchKind {
  kAsync,   ///< ASAPP's asynchronous team: sim executor (virtual time) or threads (wall time)
  kJacobi,  ///< synchronous Jacobi rounds
  kRbcd,    ///< synchronous round-robin RBCD
};
/// "async", "jacobi", "rbcd".
std::string BenchKindName(BenchKind kind);

/// One run of an experiment.
struct BenchRun {
  std::string name;                 ///< Series name in CSVs and plots, e.g. "asapp", "rtr-10Hz".
  BenchKind kind = BenchKind::kAsync;
  SolveOptions options;             ///< executor: threads honoured for kAsync, else sim
  SyncOptions sync;                 ///< schedule of kJacobi / kRbcd (scheme set from kind)
};

/// A finished run.
struct BenchOutcome {
  BenchRun run;
  SolveResult result;
  double wall_s = 0.0;              ///< Wall-clock seconds of the whole run (set-up included).
};

/// Runs one experiment run (progress lines on stderr every 10 s of run time unless quiet).
BenchOutcome RunBench(const PoseGraph& graph, const BenchRun& run);

/// Runs every run of `plan` on `jobs` worker threads (each run is single-threaded on the sim
/// executor; threads-executor runs always go one at a time, so they do not share cores). Outcomes
/// in plan order; the first exception of any run is rethrown after all finished.
std::vector<BenchOutcome> RunBenchPlan(const PoseGraph& graph, const std::vector<BenchRun>& plan, int jobs);
/// The same with run k on *graphs[k] (one plan over several datasets keeps the workers busy).
std::vector<BenchOutcome> RunBenchPlan(const std::vector<const PoseGraph*>& graphs, const std::vector<BenchRun>& plan,
                                       int jobs);

/// The median of runs that differ only in their seed: at each sample time of the first run, the
/// median over runs of the lifted cost and of the gradnorm (each taken separately, the last sample
/// at or before that time); final cost, gradnorm and wall time are medians too; poses are the
/// first run's. `runs` must not be empty.
BenchOutcome MedianOverSeeds(const std::vector<BenchOutcome>& runs);

/// One-line description of a run's settings (printed before it starts and in RESULTS).
std::string DescribeRun(const BenchRun& run);

/// Long-format CSV of all traces: run,kind,time_s,updates,lifted_cost,gradnorm,lifted_gap.
std::string BenchTracesCsv(const std::vector<BenchOutcome>& outcomes, std::optional<double> f_star);

/// The last trace sample at or before `t` (the first sample when none is), or null for an empty trace.
const TraceSample* SampleAt(const SolveResult& result, double t);

/// Writes DIR/STEM_poses.csv (robot,x,y,z) and DIR/STEM_edges.csv (i,j,inter) for a map plot.
void WriteMapFiles(const std::string& dir, const std::string& stem, const PoseGraph& graph, const Partition& partition,
                   const Poses& poses);

/// Runs the plot script (scripts/plot_bench.py by /usr/bin/python3; ASAPP_PLOT_SCRIPT and
/// ASAPP_PLOT_PYTHON override) with `args`. Returns an empty string on success, else why not.
std::string RunPlotScript(const std::vector<std::string>& args);

/// The benchmark graph directory: `flag` if set, else $ASAPP_DATASETS. Throws InvalidInput naming
/// ASAPP_DATASETS when neither gives an existing directory.
std::string ResolveDatasetsDir(const std::string& flag);

/// How a child process of a bench ended (RunChildProcess).
struct ChildOutcome {
  int status = 0;        ///< The wait status (sys/wait.h macros).
  bool killed = false;   ///< Killed by the harness at its deadline (SIGKILL).
  double wall_s = 0.0;   ///< Wall-clock seconds from fork to exit.
  double rss_mb = 0.0;   ///< The child's peak resident set (wait4 ru_maxrss), MB.
  /// The exit code, or 128 + signal when a signal ended it.
  int ExitCode() const;
};

/// Runs `args` (args[0] the executable, no shell) with stdout and stderr to the file `log`. A child
/// still running after `kill_after_s` seconds is killed with SIGKILL (`killed` set).
ChildOutcome RunChildProcess(const std::vector<std::string>& args, const std::string& log,
                             double kill_after_s = std::numeric_limits<double>::infinity());

/// Path of the running executable (/proc/self/exe), to start child runs of the same asapp.
std::string SelfExecutable();

/// The whole file at `path`; "" when it cannot be read.
std::string ReadTextFile(const std::string& path);

/// CPU model, cores, OS and compiler, one line.
std::string MachineDescription();

/// Progress line on stderr ("[bench] ...") unless --quiet.
void BenchLog(const std::string& line);

/// printf-style formatting of one number.
std::string Fmt(double value, const char* format = "%.4g");

/// Writes `text` to DIR/NAME atomically (DIR created) and returns the path.
std::string WriteBenchFile(const std::string& dir, const std::string& name, const std::string& text);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_BENCH_COMMON_H_
