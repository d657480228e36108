#include "solve_mpi.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"
#include "asapp/common/logging.h"
#include "asapp/config.h"
#include "engine/agent_setup.h"
#include "asapp/geometry/rounding.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "cli_common.h"
#include "solve_output.h"
#include "stop_signals.h"
#if ASAPP_WITH_MPI
#include "engine/mpi_executor.h"
#include "transport/mpi/mpi_env.h"
#endif

namespace asapp::cli {

void AddMpiFlags(CLI::App* solve, MpiCliFlags* flags) {
  solve->add_option("--mpi-progress-period", flags->progress_period,
                    "mpi: seconds between the progress thread's MPI calls (keeps reads of a busy rank fast "
                    "across hosts); 0 = no thread")
      ->capture_default_str();
  solve->add_option("--checkpoint-period", flags->checkpoint_period,
                    "mpi: every S seconds rank 0 writes the team's newest snapshot, rounded, to DIR/checkpoint.g2o "
                    "(atomically): if a rank dies, mpirun ends the job and the other ranks' work so far is there; "
                    "0 = never")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
}

CLI::Validator RobotGraphPathCheck() {
  return CLI::Validator(
      [](std::string& path) -> std::string {
        if (path.find("{robot}") != std::string::npos) return {};
        return CLI::ExistingFile(path);
      },
      "FILE");
}

#if !ASAPP_WITH_MPI
int RunSolveMpi(const MpiSolveRequest&) {
  throw InvalidInput("this build of asapp has no MPI transport (configured with -DASAPP_WITH_MPI=OFF)");
}
#else
namespace {


/// `--robot-graph` under mpirun: every rank gets the same argument, so "{robot}" stands for the rank.
std::string RobotGraphPath(std::string pattern, int rank) {
  const std::string key = "{robot}";
  for (std::size_t at = pattern.find(key); at != std::string::npos; at = pattern.find(key))
    pattern.replace(at, key.size(), std::to_string(rank));
  return pattern;
}

int ExitCode(const SolveResult& result) {
  if (result.termination == TerminationReason::kFailed) return kExitSolverFailed;
  return result.termination == TerminationReason::kInterrupted ? kExitInterrupted : kExitSuccess;
}

/// Rank 0: summary.json, output files, the same report as the in-process solve.
int Report(const MpiSolveRequest& q, const PoseGraph& graph, const SolveOptions& s, const SolveResult& result,
           const Poses* reference) {
  nlohmann::json summary = SolveSummaryJson(graph, s, result, reference);
  if (result.termination == TerminationReason::kFailed && result.poses.empty()) {
    std::cerr << "asapp: solve failed: " << result.message << std::endl;
    return kExitSolverFailed;
  }
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : s.robots);
  WriteSolveOutputs(q.out, graph, partition, s, result, &summary);
  std::ostringstream tail;
  tail << "step: " << DescribeChosenStep(result)
       << "\nfactorize " << result.seconds_factorize << " s, init " << result.seconds_init << " s"
       << RobustClosingLines(result) << "\nwrote " << q.out << "/" << SolveFilesWritten(result);
  Log(LogLevel::kSummary, tail.str());
  PrintSolveSummary(summary, q.json);
  if (result.termination == TerminationReason::kFailed) std::cerr << "asapp: solve failed: " << result.message << std::endl;
  return ExitCode(result);
}

int RunOnRank(const MpiSolveRequest& q, int rank) {
  SolveOptions s = q.options;
  // Inputs: rank 0 always reads the whole graph (evaluation, outputs); the others only their part.
  std::optional<PoseGraph> graph, robot_graph;
  Poses initial, reference;
  std::string error;
  bool ok = true;
  try {
    if (rank == 0 || s.robot_graph.empty()) graph.emplace(ReadG2o(q.graph));
    if (!s.robot_graph.empty()) robot_graph.emplace(ReadG2o(RobotGraphPath(s.robot_graph, rank)));
    if (!q.initial.empty()) initial = ReadG2oEstimate(q.initial, robot_graph ? *robot_graph : *graph);
    if (rank == 0 && !q.reference.empty()) reference = ReadG2oEstimate(q.reference, *graph);
  } catch (const std::exception& e) {
    ok = false;
    error = e.what();
  }
  if (!mpi::AllOk(MPI_COMM_WORLD, ok, &error)) {
    if (rank == 0) std::cerr << "asapp: error: " << error << std::endl;
    return kExitBadInput;
  }
  if (rank == 0 && q.certify) {
    const CertifySummary c = SolveCertified(*graph, CertifyOptions{});
    Log(LogLevel::kSummary, "certify: " + c.BriefReport());
    if (c.certified) {
      s.f_star = c.f_star;
      if (q.reference.empty()) reference = c.poses;
    } else {
      Log(LogLevel::kSummary, "certify: the optimum was not certified; gaps are not reported");
    }
  }
  if (rank == 0) {
    std::ostringstream head;
    head << "asapp solve " << q.graph << " over MPI: " << graph->num_poses() << " poses, " << graph->num_measurements()
         << " edges, " << graph->dim() << "D, " << s.robots << " robots\n  " << s;
    Log(LogLevel::kSummary, head.str());
  }
  MpiSolveInput input;
  input.graph = graph ? &*graph : nullptr;
  input.robot_graph = robot_graph ? &*robot_graph : nullptr;
  input.warm_start = q.initial.empty() ? nullptr : &initial;
  MpiExecutorOptions mpi_options;
  mpi_options.transport.latency = s.latency;
  mpi_options.transport.progress_period = q.flags.progress_period;
  if (rank == 0 && q.flags.checkpoint_period > 0.0) {
    CreateDirectories(q.out);
    mpi_options.checkpoint_period = q.flags.checkpoint_period;
    const PoseGraph& whole = *graph;
    mpi_options.checkpoint = [&whole, path = q.out + "/checkpoint.g2o"](const Matrix& X, double t, std::uint64_t updates) {
      std::ostringstream g2o;
      g2o << "# asapp checkpoint: t=" << t << " s, " << updates << " updates (rounded at robot 0's first pose)\n";
      WriteG2oPoses(g2o, whole, RoundWithAnchor(X, whole.dim()));
      try {
        WriteFileAtomically(path, g2o.str());
      } catch (const std::exception& e) {
        Log(LogLevel::kSummary, std::string("checkpoint: ") + e.what());
      }
    };
  }
  // mpirun turns Ctrl-C into SIGTERM for the ranks; a terminal sends SIGINT to local ranks too,
  // and SIGHUP when it closes. Any of them on any rank stops the team.
  const StopSignalScope stop_signals;
  SolveResult result;
  try {
    result = SolveMpi(MPI_COMM_WORLD, input, s, mpi_options,
                      [&](const SolveProgress& p) { PrintSolveProgress(p, s, s.robots, "asapp mpi"); },
                      StopSignalScope::Flag());
  } catch (const MpiUsageError& e) {
    if (rank == 0) std::cerr << "asapp: error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const InvalidInput& e) {
    if (rank == 0) std::cerr << "asapp: error: " << e.what() << std::endl;
    return kExitBadInput;
  }
  int code = rank == 0 ? Report(q, *graph, s, result, reference.empty() ? nullptr : &reference) : ExitCode(result);
  MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return code;
}

}  // namespace

int RunSolveMpi(const MpiSolveRequest& q) {
  std::string error;
  if (!mpi::InitMpi(nullptr, nullptr, &error)) {
    std::cerr << "asapp: error: " << error << std::endl;
    mpi::FinalizeMpi();
    return kExitSolverFailed;
  }
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) SetLogLevel(LogLevel::kSilent);  // one report, from rank 0
  int code = kExitSolverFailed;
  try {
    code = RunOnRank(q, rank);
  } catch (const std::exception& e) {
    // Past start-up a peer may be inside a collective this rank never reaches: abort the job.
    std::cerr << "asapp: rank " << rank << ": internal error: " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, kExitSolverFailed);
  }
  mpi::FinalizeMpi();
  return code;
}
#endif

}  // namespace asapp::cli
