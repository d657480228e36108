// `asapp solve GRAPH --robots N [options]`: the distributed ASAPP solve (docs/INTERFACES.md "asapp solve options").
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/common/quote.h"
#include "asapp/config.h"
#include "engine/agent_setup.h"
#include "asapp/engine/executors.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "cli_common.h"
#include "solve_mpi.h"
#include "solve_lcm.h"
#include "robust_flags.h"
#include "solve_output.h"
#include "stop_signals.h"

namespace asapp::cli {
namespace {

struct SolveCliOptions {
  std::string graph;
  std::string transport = "threads";
  std::string init = "chordal";
  std::string chordal_solver = "auto";
  std::string refine = "auto";
  std::string gnc_stages = "auto";
  bool gnc_calibrate = false;
  std::string accel = "none";
  std::string initial;
  std::string step = "auto";
  std::string local_solver = "gradient";
  std::string reference;
  std::string out = "asapp-out";
  std::string straggle;
  int robot = -1;
  double f_star = 0.0;
  bool have_f_star = false;
  bool certify = false;
  bool no_precond = false;
  bool no_safeguard = false;
  bool json = false;
  RobustFlags robust;
  SolveOptions solve;
  MpiCliFlags mpi;
  LcmCliFlags lcm;
};

SolveOptions Resolve(SolveCliOptions& o) {
  SolveOptions s = o.solve;
  const auto executor = ParseExecutor(o.transport);
  if (!executor) throw InvalidInput("expected --transport sim, threads, mpi or lcm, found '" + QuoteInput(o.transport) + "'");
  s.executor = *executor;
  if (s.executor == ExecutorKind::kMpi && !ASAPP_WITH_MPI)
    throw InvalidInput("this build of asapp has no MPI transport (configured with -DASAPP_WITH_MPI=OFF)");
  if (s.executor == ExecutorKind::kLcm && !ASAPP_WITH_LCM)
    throw InvalidInput("this build of asapp has no LCM transport (configured with -DASAPP_WITH_LCM=OFF)");
  if (o.robot >= 0 && s.executor != ExecutorKind::kLcm) throw InvalidInput("--robot is for --transport lcm only");
  s.robot = o.robot;
  if (o.mpi.checkpoint_period > 0.0 && s.executor != ExecutorKind::kMpi)
    throw InvalidInput("--checkpoint-period runs with --transport mpi (the other transports write their current "
                       "solution when stopped; an LCM robot's own part is in robot_K.g2o)");
  if (!s.robot_graph.empty() && s.executor != ExecutorKind::kMpi && s.executor != ExecutorKind::kLcm)
    throw InvalidInput("--robot-graph is for --transport mpi or lcm (one robot per process)");
  if (!o.straggle.empty()) {
    const std::size_t colon = o.straggle.find(':');
    char* end_k = nullptr;
    char* end_f = nullptr;
    const long k = colon == std::string::npos ? -1 : std::strtol(o.straggle.c_str(), &end_k, 10);
    const double f = colon == std::string::npos ? 0.0 : std::strtod(o.straggle.c_str() + colon + 1, &end_f);
    if (colon == std::string::npos || end_k != o.straggle.c_str() + colon || colon == 0 || k < 0 ||
        end_f != o.straggle.c_str() + o.straggle.size() || !(f >= 1.0))
      throw InvalidInput("expected --straggle K:F (robot K, slow-down factor F >= 1, e.g. 2:10), found '" + QuoteInput(o.straggle) + "'");
    s.straggle_robot = static_cast<int>(k);
    s.straggle_factor = f;
  }
  const auto init = ParseInitMethod(o.init);
  if (!init || *init == InitMethod::kWarmStart)
    throw InvalidInput("expected --init odometry, spanning-tree or chordal, found '" + QuoteInput(o.init) + "'");
  s.init = *init;
  const auto chordal_solver = ParseChordalSolver(o.chordal_solver);
  if (!chordal_solver) throw InvalidInput("expected --chordal-solver auto, krylov or jacobi, found '" + QuoteInput(o.chordal_solver) + "'");
  s.chordal_solver = *chordal_solver;
  const auto refine = ParseTeamRefine(o.refine);
  if (!refine) throw InvalidInput("expected --refine auto, rtr or none, found '" + QuoteInput(o.refine) + "'");
  s.refine = *refine;
  const auto gnc_stages = ParseGncStages(o.gnc_stages);
  if (!gnc_stages) throw InvalidInput("expected --gnc-stages auto, rounds or loop, found '" + QuoteInput(o.gnc_stages) + "'");
  s.gnc_stages = *gnc_stages;
  s.gnc_calibrate = o.gnc_calibrate;
  if (o.accel != "none" && o.accel != "momentum")
    throw InvalidInput("expected --accel none or momentum, found '" + QuoteInput(o.accel) + "'");
  s.momentum = o.accel == "momentum";
  if (o.step == "auto") {
    s.step_rule = StepRule::kAuto;
  } else if (o.step == "theorem1") {
    s.step_rule = StepRule::kTheorem1;
  } else {
    char* end = nullptr;
    const double v = std::strtod(o.step.c_str(), &end);
    if (o.step.empty() || end != o.step.c_str() + o.step.size() || !(v > 0.0) || !std::isfinite(v))
      throw InvalidInput("expected --step auto, theorem1 or a positive number, found '" + QuoteInput(o.step) + "'");
    s.step = v;
  }
  const auto local_solver = ParseLocalSolver(o.local_solver);
  if (!local_solver) throw InvalidInput("expected --local-solver gradient or rtr, found '" + QuoteInput(o.local_solver) + "'");
  s.local_solver = *local_solver;
  s.precondition = !o.no_precond;
  s.safeguard = !o.no_safeguard;
  if (o.have_f_star) s.f_star = o.f_star;
  CheckRobustFlags(o.robust, "solve");
  if (!o.robust.enabled() && (o.gnc_stages != "auto" || o.gnc_calibrate))
    throw InvalidInput("solve: --gnc-stages and --gnc-calibrate need --robust gnc-tls");
  s.robust.enabled = o.robust.enabled();
  if (o.robust.threshold_given) s.robust.threshold_sq = o.robust.threshold_sq;
  s.robust.mu_factor = o.robust.mu_factor;
  s.robust.robust_odometry = o.robust.robust_odometry;
  std::string error;
  if (!s.IsValid(&error)) throw InvalidInput(error);
  return s;
}

int RunSolve(SolveCliOptions& o) {
  const SolveOptions s = Resolve(o);
  if (s.executor == ExecutorKind::kMpi) return RunSolveMpi({o.graph, o.initial, o.reference, o.out, o.certify, o.json, s, o.mpi});
  if (s.executor == ExecutorKind::kLcm) {
    const StopSignalScope stop_signals;
    return RunSolveLcm({o.graph, o.initial, o.reference, o.out, o.certify, o.json}, s, o.lcm, StopSignalScope::Flag());
  }
  const PoseGraph graph = ReadG2o(o.graph);
  Poses initial, reference;
  if (!o.initial.empty()) initial = ReadG2oEstimate(o.initial, graph);
  if (!o.reference.empty()) reference = ReadG2oEstimate(o.reference, graph);
  SolveOptions s_final = s;
  if (o.certify) {
    // The centralized certifying solver gives f* (and the reference for RMSEs unless one was given).
    const CertifySummary c = SolveCertified(graph, CertifyOptions{});
    Log(LogLevel::kSummary, "certify: " + c.BriefReport());
    if (c.certified) {
      s_final.f_star = c.f_star;
      if (o.reference.empty()) reference = c.poses;
    } else {
      Log(LogLevel::kSummary, "certify: the optimum was not certified; gaps are not reported");
    }
  }
  const bool have_reference = !reference.empty();
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : s.robots);
  {
    std::ostringstream head;
    head << "asapp solve " << o.graph << ": " << graph.num_poses() << " poses, " << graph.num_measurements()
         << " edges, " << graph.dim() << "D, " << partition.num_robots << " robots\n  " << s;
    Log(LogLevel::kSummary, head.str());
  }
  // Until the outputs are written, a stop signal only asks the solve to stop (a second one too).
  const StopSignalScope stop_signals;
  const SolveResult result = SolveInProcess(graph, s_final, o.initial.empty() ? nullptr : &initial,
                                            [&](const SolveProgress& p) { PrintSolveProgress(p, s_final, partition.num_robots); },
                                            StopSignalScope::Flag());
  nlohmann::json summary = SolveSummaryJson(graph, s_final, result, have_reference ? &reference : nullptr);
  if (result.termination == TerminationReason::kFailed && result.poses.empty()) {
    std::cerr << "asapp: solve failed: " << result.message << std::endl;
    return kExitSolverFailed;
  }
  WriteSolveOutputs(o.out, graph, partition, s_final, result, &summary);
  {
    std::ostringstream tail;
    tail << "step: " << DescribeChosenStep(result)
         << "\ninit: " << result.init << ", " << result.init_rounds << " rounds, " << result.init_messages
         << " messages; factorize " << result.seconds_factorize << " s";
    if (!result.refine.method.empty())
      tail << "\nrefine: " << result.refine.method << " in rounds, " << result.refine.iterations << " iterations, "
           << result.refine.tcg_iterations << " tCG, " << result.refine.exchanges << " exchanges, "
           << result.refine.seconds << " s, " << result.refine.termination
           << (result.refine.coarse_levels > 0 ? ", coarse levels " + std::to_string(result.refine.coarse_levels) : "");
    tail << RobustClosingLines(result) << "\nwrote " << o.out << "/" << SolveFilesWritten(result);
    Log(LogLevel::kSummary, tail.str());
  }
  PrintSolveSummary(summary, o.json);
  if (result.termination == TerminationReason::kFailed) {
    std::cerr << "asapp: solve failed: " << result.message << std::endl;
    return kExitSolverFailed;
  }
  return result.termination == TerminationReason::kInterrupted ? kExitInterrupted : kExitSuccess;
}

}  // namespace

void RegisterSolveCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandBody& body) {
  auto o = std::make_shared<SolveCliOptions>();
  CLI::App* cmd = app.add_subcommand("solve", "Distributed ASAPP solve of a pose graph by a team of robots");
  cmd->footer(
      "Each robot owns a block of poses (contiguous, or by the robot letter of symbol keys), optimises\n"
      "asynchronously on a Poisson clock with preconditioned Riemannian gradient steps, and shares\n"
      "only its separator poses. Progress goes to stderr; results to DIR.\n\n"
      "Examples:\n"
      "  asapp solve data/sim5/graph.g2o --robots 5 --reference data/sim5/ground_truth.g2o\n"
      "  asapp solve $ASAPP_DATASETS/CSAIL.g2o --robots 5 --certify --out csail-out   # defaults, with gaps\n"
      "  # the team certifies itself (no central machine) and escapes saddles up to rank 7:\n"
      "  asapp solve $ASAPP_DATASETS/parking-garage.g2o --robots 5 --verify --max-rank 7 --out garage-out\n"
      "  # the paper's Table I setting (virtual time, publish every 0.1 s, its step and start):\n"
      "  asapp solve $ASAPP_DATASETS/CSAIL.g2o --robots 5 --transport sim --comm-period 0.1 --step 0.1 \\\n"
      "      --init spanning-tree --f-star 31.703716 --time-limit 60 --out csail-paper\n\n"
      "Defaults (docs/DEFAULTS.md): step auto (0.5, safeguarded), init chordal, rate 0 except sim (1000 Hz).");
  cmd->add_option("GRAPH", o->graph, "Pose graph (g2o, 2D or 3D)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--transport", o->transport, "Executor: sim (virtual time), threads, mpi, lcm")->capture_default_str();
  cmd->add_option("--robots", o->solve.robots, "Team size")->capture_default_str();
  cmd->add_option("--robot", o->robot, "This process's robot (lcm only)");
  cmd->add_option("--robot-graph", o->solve.robot_graph,
                  "This robot's own part only (mpi, lcm): its measurements and inter-robot edges, symbol keys")
      ->check(RobotGraphPathCheck());
  cmd->add_option("--straggle", o->straggle, "K:F slows robot K's updates by the factor F (tests, benchmarks)");
  cmd->add_option("--rank", o->solve.rank, "Relaxation rank r")->capture_default_str();
  cmd->add_option("--init", o->init,
                  "Initialisation: chordal (spanning tree, then the team's chordal relaxation), spanning-tree, odometry")
      ->capture_default_str();
  cmd->add_option("--accel", o->accel,
                  "Acceleration of each robot's update: none (the paper's ASAPP step) or momentum (along the "
                  "robot's last change, restarted when its local cost would rise; needs the safeguard)")
      ->capture_default_str();
  cmd->add_option("--chordal-solver", o->chordal_solver,
                  "How the team solves the chordal relaxation (--init chordal): krylov (conjugate gradients in "
                  "rounds with team sums; sim, threads and mpi), jacobi (asynchronous block Jacobi steps; any "
                  "transport), auto (krylov where it runs, else jacobi)")
      ->capture_default_str();
  cmd->add_option("--refine", o->refine,
                  "After the start, the team takes Riemannian trust-region steps in synchronous rounds (each robot "
                  "sends its neighbours separator values and adds to team sums; private poses stay put) until the "
                  "global gradnorm reaches --grad-tol, then the asynchronous loop takes over if needed: rtr (threads; mpi, "
                  "every rank in lockstep once the team is initialised; sim when asked, each round costing one update "
                  "period plus --latency of virtual time; lcm over lossy datagrams with re-sends and bounded waits, "
                  "the loop taking over if a robot goes silent), none (straight to the asynchronous ASAPP loop), "
                  "auto (rtr on threads, mpi and lcm unless --latency, --drop-rate, --straggle, --comm-period > 0 or "
                  "--rate > 0 is given; none in sim)")
      ->capture_default_str();
  cmd->add_option("--gnc-stages", o->gnc_stages,
                  "gnc-tls: what solves the weighted problem between a robot's stage ends (each robot still "
                  "decides its own weights, from its own poses and its neighbours' separators): rounds (the "
                  "team's trust-region rounds; threads, mpi and lcm, sim with --refine rtr), loop (the asynchronous "
                  "loop's updates; every transport, slow on long trajectories), auto (rounds where the team "
                  "refines in rounds: threads, mpi and lcm unless a simulated network or --refine none, sim with "
                  "--refine rtr; else loop)")
      ->capture_default_str();
  cmd->add_flag("--gnc-calibrate", o->gnc_calibrate,
                "gnc-tls with the stages in rounds: after every robot settled, pool the residuals of the kept "
                "closures; when 10x their 99th percentile is below half the default threshold (information "
                "matrices far more conservative than the noise), run GNC again from the start at that "
                "threshold (as `asapp certify --gnc-calibrate`; off by default)");
  cmd->add_option("--refine-coarse", o->solve.refine_coarse_levels,
                  "Levels of the refinement's coarse preconditioner: besides its own factor, each robot corrects "
                  "the rigid motion (1 level) or piecewise-linear bends (L hat functions along its poses) of whole "
                  "robots from one small team system, the modes block Jacobi alone is slow on (long trajectories, "
                  "many robots, strongly coupled robots); capped so that the team's coarse dimension stays near "
                  "512 (128 over lcm); 0: block Jacobi alone; 0..64")
      ->capture_default_str();
  cmd->add_option("--initial", o->initial, "Warm start from an estimate (g2o VERTEX lines)")->check(CLI::ExistingFile);
  cmd->add_option("--step", o->step,
                  "Step size: auto (0.5 preconditioned, 1/L plain; safeguarded: a robot halves a step that would raise "
                  "its own local cost), theorem1 (the paper's delay-dependent bound, inputs printed), or a number")
      ->capture_default_str();
  cmd->add_flag("--no-precond", o->no_precond, "Plain Riemannian gradient steps (no preconditioner)");
  cmd->add_flag("--no-safeguard", o->no_safeguard, "Never backtrack: the paper's constant step even if a robot's cost rises");
  cmd->add_option("--local-solver", o->local_solver,
                  "Update per clock tick: gradient (one ASAPP step) or rtr (a Riemannian trust-region solve of the local problem)")
      ->capture_default_str();
  cmd->add_option("--rtr-iterations", o->solve.rtr_iterations, "Outer RTR iterations per tick with --local-solver rtr")
      ->capture_default_str();
  cmd->add_option_function<double>(
         "--rate", [o](const double& hz) { o->solve.rate_hz = hz; },
         "Poisson clock rate per robot, Hz; 0 = as fast as possible [default: 0 on threads, mpi and lcm; 1000 "
         "on sim, whose clock is virtual]");
  cmd->add_option("--comm-period", o->solve.comm_period, "Seconds between publications; 0 = every update")->capture_default_str();
  cmd->add_option("--latency", o->solve.latency, "Added in-flight latency of every message, s")->capture_default_str();
  cmd->add_option("--drop-rate", o->solve.drop_rate,
                  "Drop this fraction of the messages a robot receives, at random (loss tests; every transport)")
      ->capture_default_str();
  cmd->add_option("--time-limit", o->solve.time_limit, "Stop after this many seconds (virtual for sim)")->capture_default_str();
  cmd->add_option("--max-updates", o->solve.max_updates, "Stop when every robot did this many updates (0 = no limit)");
  cmd->add_option("--grad-tol", o->solve.grad_tol, "Stop when the team's gradnorm is below this (each robot tests its local gradnorm against it / "
                  "sqrt(robots))")->capture_default_str();
  cmd->add_option("--f-star", o->f_star, "Reference optimum f* for optimality gaps")->each([o](const std::string&) { o->have_f_star = true; });
  cmd->add_flag("--certify", o->certify, "Compute f* (and the reference poses) with the certifying solver first");
  cmd->add_flag("--verify", o->solve.verify,
                "After converging, the team certifies its own result (lambda_min of Q - Lambda, robot by robot, "
                "every transport) and climbs the staircase at a saddle");
  cmd->add_option("--max-rank", o->solve.max_rank, "Highest rank of the --verify staircase (0: --rank + 2)")
      ->capture_default_str();
  cmd->add_option("--eta-rel", o->solve.verify_eta_relative,
                  "--verify: certified when lambda_min >= -eta, eta = eta-rel * max diag Q")
      ->capture_default_str();
  cmd->add_option("--reference", o->reference, "Reference poses (g2o VERTEX lines) for RMSEs")->check(CLI::ExistingFile);
  cmd->add_option("--trace-period", o->solve.trace_period, "Seconds between trace.csv samples")->capture_default_str();
  cmd->add_option("--seed", o->solve.seed, "Seed of all randomness (clocks, lift)")->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_flag("--json", o->json, "Print summary.json to stdout");
  RegisterRobustFlags(cmd, &o->robust);
  AddMpiFlags(cmd, &o->mpi);
  AddLcmFlags(cmd, &o->lcm);
  cmd->callback([o, &body] { body = [o] { return RunSolve(*o); }; });
}

}  // namespace asapp::cli
