// `asapp bench fig2` and `asapp bench fig3`: the paper's Fig. 2 (ASAPP against per-robot RTR at
// 1, 10, 100 Hz and the synchronous baselines, comm-period 0.5 s) and Fig. 3 (ASAPP over a sweep
// of comm-periods) on the `asapp simulate` default scenario. Asynchronous runs use the sim
// executor's virtual time by default (compute is free there, which favours the RTR baseline), or
// wall-clock time on the threads executor with --executor threads. Each asynchronous series is the
// median over --seeds seeds (Poisson clocks and publication phases differ per seed).
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/simulation.h"
#include "asapp/solver/certifying_solver.h"
#include "bench_commands.h"
#include "bench_common.h"
#include "cli_common.h"

namespace asapp::cli {
namespace {

struct ScenarioOptions {
  BenchCommonOptions common;
  double time_limit = 60.0;
  double rate_hz = 1000.0;
  int rtr_iterations = 10;
  std::string executor = "sim";  // of the asynchronous runs: sim (virtual time) or threads (wall time)
  int seeds = 3;                 // asynchronous runs: median over seeds 1..seeds
  int jobs = 2;                  // sim runs in parallel
  std::vector<double> comm_periods = {0.05, 0.1, 0.5, 1.0, 2.0};  // fig3
};

/// The scenario (the `asapp simulate` default, or 5 x 20 poses with --quick) and its certified f*.
struct Scenario {
  SimulatedScenario sim;
  double f_star = 0.0;
  double certify_seconds = 0.0;
};

Scenario MakeScenario(const ScenarioOptions& o) {
  SimulationOptions so;
  if (o.common.quick) so.poses_per_robot = 20;
  Scenario s{SimulateScenario(so), 0.0, 0.0};
  CreateDirectories(o.common.out);
  WriteG2o(o.common.out + "/graph.g2o", s.sim.graph);
  const CertifySummary c = SolveCertified(s.sim.graph, CertifyOptions{});
  if (!c.certified) throw std::runtime_error("the certifying solver did not certify the scenario's optimum");
  s.f_star = c.f_star;
  s.certify_seconds = c.seconds;
  BenchLog("scenario: " + std::to_string(so.robots) + " robots x " + std::to_string(so.poses_per_robot) + " poses, " +
           std::to_string(s.sim.graph.num_measurements()) + " edges; f* = " + Fmt(s.f_star, "%.6f") +
           " (asapp certify, " + Fmt(c.seconds, "%.2f") + " s)");
  return s;
}

/// ASAPP as in the paper's section VI-A: gamma = 5e-4, no preconditioner, odometry init.
SolveOptions PaperAsapp(const ScenarioOptions& o, double f_star, double comm_period) {
  SolveOptions s;
  s.executor = o.executor == "sim" ? ExecutorKind::kSim : ExecutorKind::kThreads;
  s.robots = 5;
  s.init = InitMethod::kOdometry;
  s.step = 5e-4;
  s.precondition = false;
  s.rate_hz = o.rate_hz;
  s.comm_period = comm_period;
  s.time_limit = o.time_limit;
  s.grad_tol = 0.0;  // curves over the whole time span
  s.f_star = f_star;
  s.trace_period = o.time_limit / 600.0;
  return s;
}

/// Runs `plan`: every asynchronous run once per seed 1..o.seeds (the series is their median),
/// synchronous runs once (they have no clocks).
std::vector<BenchOutcome> RunSeeded(const Scenario& sc, const ScenarioOptions& o, const std::vector<BenchRun>& plan) {
  std::vector<BenchRun> expanded;
  std::vector<std::size_t> owner;
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const int n = plan[k].kind == BenchKind::kAsync ? std::max(1, o.seeds) : 1;
    for (int seed = 1; seed <= n; ++seed) {
      BenchRun r = plan[k];
      r.options.seed = static_cast<std::uint64_t>(seed);
      expanded.push_back(r);
      owner.push_back(k);
    }
  }
  const std::vector<BenchOutcome> all = RunBenchPlan(sc.sim.graph, expanded, o.jobs);
  std::vector<BenchOutcome> out;
  for (std::size_t k = 0; k < plan.size(); ++k) {
    std::vector<BenchOutcome> mine;
    for (std::size_t j = 0; j < all.size(); ++j)
      if (owner[j] == k) mine.push_back(all[j]);
    out.push_back(MedianOverSeeds(mine));
  }
  return out;
}

std::string SeriesValues(const BenchOutcome& b, double f_star, const std::vector<double>& times, bool gap) {
  std::ostringstream s;
  for (double t : times) {
    const TraceSample* x = SampleAt(b.result, t);
    s << " | " << (x ? Fmt(gap ? x->lifted_cost - f_star : x->gradnorm, "%.4g") : "-");
  }
  return s.str();
}

/// Markdown summary of the runs at `times`, the ordering test, and the CSV files.
int Report(const std::string& figure, const ScenarioOptions& o, const Scenario& sc, const std::vector<BenchOutcome>& runs,
           const std::vector<double>& times, const std::vector<std::string>& reference_runs) {
  const std::string& dir = o.common.out;
  WriteBenchFile(dir, "traces.csv", BenchTracesCsv(runs, sc.f_star));
  std::ostringstream csv, md;
  csv << "run,kind,local_solver,step,precondition,rate_hz,comm_period,round_s,time_s,lifted_gap,gradnorm,final_gap,"
         "final_gradnorm,updates,wall_s\n";
  md << "| run | settings |";
  for (double t : times) md << " gap@" << Fmt(t, "%g") << "s |";
  for (double t : times) md << " gradnorm@" << Fmt(t, "%g") << "s |";
  md << " rounded gap | wall s |\n|---|---|";
  for (std::size_t k = 0; k < 2 * times.size() + 2; ++k) md << "---|";
  md << '\n';
  for (const BenchOutcome& b : runs) {
    const SolveOptions& op = b.run.options;
    const double round_s = b.run.kind == BenchKind::kAsync ? 0.0 : SyncRoundSeconds(b.run.sync, op);
    for (double t : times) {
      const TraceSample* x = SampleAt(b.result, t);
      csv << b.run.name << ',' << BenchKindName(b.run.kind) << ',' << LocalSolverName(op.local_solver) << ','
          << (op.step ? Fmt(*op.step, "%.6g") : "auto") << ',' << (op.precondition ? 1 : 0) << ',' << Fmt(op.Rate(), "%g")
          << ',' << Fmt(op.comm_period, "%g") << ',' << Fmt(round_s, "%g") << ',' << Fmt(t, "%g") << ','
          << Fmt(x->lifted_cost - sc.f_star, "%.10g") << ',' << Fmt(x->gradnorm, "%.10g") << ','
          << Fmt(b.result.cost - sc.f_star, "%.10g") << ',' << Fmt(b.result.gradnorm, "%.10g") << ','
          << b.result.total_updates << ',' << Fmt(b.wall_s, "%.3f") << '\n';
    }
    std::string settings = DescribeRun(b.run);
    settings = settings.substr(settings.find(':') + 2);
    md << "| " << b.run.name << " | " << settings << SeriesValues(b, sc.f_star, times, true)
       << SeriesValues(b, sc.f_star, times, false) << " | " << Fmt(b.result.cost - sc.f_star, "%.4g") << " | "
       << Fmt(b.wall_s, "%.1f") << " |\n";
  }
  WriteBenchFile(dir, "summary.csv", csv.str());
  md << "\nf* = " << Fmt(sc.f_star, "%.6f") << " (certified by the centralized solver in " << Fmt(sc.certify_seconds, "%.2f")
     << " s). Gaps are lifted gaps f(X) - f* in asapp's scaling (no 1/2); the paper's scaling is 0.5x.\n"
     << (o.executor == "sim" ? "Time of asynchronous runs is the sim executor's virtual time (compute is free; every update "
                               "takes 1/rate)"
                             : "Time of asynchronous runs is wall-clock time on the threads executor (one thread per robot; "
                               "updates and RTR solves cost their real time)")
     << "; synchronous rounds are converted with the fixed round length given in their settings. Asynchronous "
        "series: median over seeds 1.."
     << o.seeds << " at each sample time.\n";
  // Ordering: each reference (ASAPP) run against every baseline at each time, in gap and gradnorm.
  for (const std::string& reference_run : reference_runs) {
    const BenchOutcome* ref = nullptr;
    for (const BenchOutcome& b : runs)
      if (b.run.name == reference_run) ref = &b;
    if (ref == nullptr) continue;
    for (double t : times) {
      const TraceSample* r = SampleAt(ref->result, t);
      std::vector<std::string> behind;
      for (const BenchOutcome& b : runs) {
        if (&b == ref || b.run.name.rfind("asapp", 0) == 0) continue;
        const TraceSample* x = SampleAt(b.result, t);
        if (!(r->lifted_cost < x->lifted_cost) || !(r->gradnorm < x->gradnorm)) behind.push_back(b.run.name);
      }
      md << "\nordering at t = " << Fmt(t, "%g") << " s: " << reference_run;
      if (behind.empty()) {
        md << " ahead of every baseline in gap and gradnorm";
      } else {
        md << " NOT ahead of";
        for (const std::string& n : behind) md << ' ' << n;
      }
    }
    md << '\n';
  }
  WriteBenchFile(dir, figure + ".md", md.str());
  std::cout << md.str();
  if (o.common.no_plots) return kExitSuccess;
  const std::string png = dir + "/" + figure + ".png";
  const std::string metrics = figure == "fig3" ? "gradnorm" : "lifted_gap,gradnorm";
  std::string err = RunPlotScript({"curves", dir + "/traces.csv", "--out", png, "--metrics", metrics, "--title",
                                   figure == "fig3" ? "ASAPP over comm-periods (5 robots, simulated)"
                                                    : "ASAPP vs baselines, comm-period 0.5 s (5 robots, simulated)"});
  if (err.empty()) {
    const Partition partition = PartitionGraph(sc.sim.graph, 0);
    WriteMapFiles(dir, "map", sc.sim.graph, partition, runs.front().result.poses);
    err = RunPlotScript({"map", dir + "/map_poses.csv", dir + "/map_edges.csv", "--out", dir + "/" + figure + "_map.png",
                         "--title", runs.front().run.name + " estimate (robot 0's frame)"});
  }
  BenchLog(err.empty() ? "plots: " + png + ", " + dir + "/" + figure + "_map.png" : "plots skipped: " + err);
  return kExitSuccess;
}

int RunFig2(ScenarioOptions& o) {
  if (o.common.out.empty()) o.common.out = "asapp-bench/fig2";
  if (o.common.quick) o.time_limit = std::min(o.time_limit, 3.0);
  const Scenario sc = MakeScenario(o);
  std::vector<BenchRun> plan;
  const SolveOptions asapp = PaperAsapp(o, sc.f_star, 0.5);
  plan.push_back({"asapp", BenchKind::kAsync, asapp, {}});
  // Our setting on the same schedule: the preconditioned step. 0.02 came from a sweep on this
  // scenario (sim, seed 1, gap/gradnorm at 10 s: 0.01 700/299, 0.015 547/277, 0.02 547/273,
  // 0.03 1785/432, 0.05 3278/509, 0.1 3993/252 but 337 at 60 s); staleness of up to 2500 team
  // updates (comm-period 0.5 s at 1000 Hz) punishes larger steps.
  SolveOptions precond = asapp;
  precond.precondition = true;
  precond.step = 0.02;
  plan.push_back({"asapp-precond", BenchKind::kAsync, precond, {}});
  for (double rate : {1.0, 10.0, 100.0}) {
    SolveOptions rtr = asapp;
    rtr.local_solver = LocalSolver::kTrustRegion;
    rtr.rtr_iterations = o.rtr_iterations;
    rtr.rate_hz = rate;
    rtr.step.reset();
    rtr.precondition = true;  // the RTR's preconditioner (Q_aa + delta I)
    plan.push_back({"rtr-" + Fmt(rate, "%g") + "Hz", BenchKind::kAsync, rtr, {}});
  }
  plan.push_back({"jacobi", BenchKind::kJacobi, asapp, {}});
  SolveOptions rbcd = plan[2].options;  // RTR on the active block (dpgo's local solver)
  rbcd.rate_hz = o.rate_hz;
  plan.push_back({"rbcd", BenchKind::kRbcd, rbcd, SyncOptions{SyncScheme::kRbcd, 0.0, 1}});
  const std::vector<BenchOutcome> runs = RunSeeded(sc, o, plan);
  std::vector<double> times = {10.0, 30.0, 60.0};
  if (o.common.quick) times = {1.0, 2.0, 3.0};
  return Report("fig2", o, sc, runs, times, {"asapp", "asapp-precond"});
}

int RunFig3(ScenarioOptions& o) {
  if (o.common.out.empty()) o.common.out = "asapp-bench/fig3";
  if (o.common.quick) {
    o.time_limit = std::min(o.time_limit, 3.0);
    o.comm_periods = {0.1, 1.0};
  }
  const Scenario sc = MakeScenario(o);
  std::vector<BenchRun> plan;
  for (double p : o.comm_periods)
    plan.push_back({"asapp-comm-" + Fmt(p, "%g") + "s", BenchKind::kAsync, PaperAsapp(o, sc.f_star, p), {}});
  // Synchronous baselines at the Fig. 2 comm-period, with ASAPP's update rule / dpgo's RTR.
  const SolveOptions mid = PaperAsapp(o, sc.f_star, 0.5);
  plan.push_back({"jacobi-comm-0.5s", BenchKind::kJacobi, mid, {}});
  SolveOptions rbcd = mid;
  rbcd.local_solver = LocalSolver::kTrustRegion;
  rbcd.rtr_iterations = o.rtr_iterations;
  rbcd.step.reset();
  rbcd.precondition = true;
  plan.push_back({"rbcd-comm-0.5s", BenchKind::kRbcd, rbcd, SyncOptions{SyncScheme::kRbcd, 0.0, 1}});
  const std::vector<BenchOutcome> runs = RunSeeded(sc, o, plan);
  std::vector<double> times = {10.0, 30.0, 60.0};
  if (o.common.quick) times = {1.0, 2.0, 3.0};
  return Report("fig3", o, sc, runs, times, {});
}

void AddScenarioFlags(CLI::App* cmd, ScenarioOptions& o) {
  cmd->add_option("--out", o.common.out, "Output directory (default asapp-bench/<figure>)");
  cmd->add_flag("--quick", o.common.quick, "Reduced size for tests: 5 x 20 poses, 3 s");
  cmd->add_flag("--no-plots", o.common.no_plots, "Write CSVs only");
  cmd->add_option("--time-limit", o.time_limit, "Virtual seconds per run")->capture_default_str();
  cmd->add_option("--rate", o.rate_hz, "ASAPP's Poisson clock rate, Hz")->capture_default_str();
  cmd->add_option("--rtr-iterations", o.rtr_iterations, "Baseline: RTR outer iterations per update")->capture_default_str();
  cmd->add_option("--executor", o.executor, "Asynchronous runs on sim (virtual time) or threads (wall-clock time)")
      ->check(CLI::IsMember({"threads", "sim"}))
      ->capture_default_str();
  cmd->add_option("--seeds", o.seeds, "Asynchronous runs: each series is the median over seeds 1..N")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  cmd->add_option("--jobs", o.jobs, "Sim runs in parallel (threads runs go one at a time)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
}

}  // namespace

void RegisterBenchFigureCommands(CLI::App& bench, CommandBody& body) {
  auto f2 = std::make_shared<ScenarioOptions>();
  CLI::App* fig2 = bench.add_subcommand("fig2", "Paper's Fig. 2: ASAPP vs per-robot RTR at 1/10/100 Hz and synchronous baselines");
  fig2->footer(
      "The `asapp simulate` default scenario (5 robots x 100 poses), comm-period 0.5 s, odometry init.\n"
      "Runs: asapp (gamma 5e-4, no preconditioner, 1000 Hz: the paper's), asapp-precond (step 0.02),\n"
      "rtr-1Hz/10Hz/100Hz (each robot runs RTR on its local problem at that rate), jacobi and rbcd\n"
      "(synchronous rounds). Asynchronous series are medians over --seeds seeds, on the sim executor\n"
      "(virtual time, compute free) or --executor threads (wall-clock time, one run at a time).\n"
      "Writes DIR/{graph.g2o,traces.csv,summary.csv,fig2.md,fig2.png,fig2_map.png}.\n\n"
      "Examples:\n"
      "  asapp bench fig2 --out results/fig2\n"
      "  asapp bench fig2 --quick --out /tmp/fig2");
  AddScenarioFlags(fig2, *f2);
  fig2->callback([f2, &body] { body = [f2] { return RunFig2(*f2); }; });

  auto f3 = std::make_shared<ScenarioOptions>();
  CLI::App* fig3 = bench.add_subcommand("fig3", "Paper's Fig. 3: ASAPP's gradnorm over a sweep of comm-periods");
  fig3->footer(
      "ASAPP as in fig2 (gamma 5e-4, no preconditioner) for each comm-period, plus the synchronous\n"
      "baselines at 0.5 s. Writes DIR/{graph.g2o,traces.csv,summary.csv,fig3.md,fig3.png,fig3_map.png}.\n\n"
      "Examples:\n"
      "  asapp bench fig3 --out results/fig3\n"
      "  asapp bench fig3 --comm-periods 0.1,1,5 --time-limit 30");
  AddScenarioFlags(fig3, *f3);
  fig3->add_option("--comm-periods", f3->comm_periods, "Comm-periods to sweep, s")->delimiter(',')->capture_default_str();
  fig3->callback([f3, &body] { body = [f3] { return RunFig3(*f3); }; });
}

}  // namespace asapp::cli
