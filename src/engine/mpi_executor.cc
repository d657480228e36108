// The `mpi` executor (see asapp/engine/mpi_executor.h).
#include "asapp/engine/mpi_executor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <random>
#include <thread>

#include "asapp/agent/step_size.h"
#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/engine/agent_loop.h"
#include "asapp/engine/agent_setup.h"
#include "asapp/engine/executors_internal.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/solver/local_gradient_step.h"
#include "asapp/transport/id_translation.h"
#include "asapp/transport/mpi/mpi_env.h"
#include "asapp/transport/fault_injection.h"
#include "mpi_snapshot.h"

namespace asapp {
namespace {

using mpi::AllOk;
using mpi::CheckMpi;
using mpi::MpiCallLock;

// Per-rank record gathered at the end (doubles; counts stay exact below 2^53).
enum Field {
  kUpdates, kSent, kReceived, kRejected, kBytesSent, kBytesReceived, kInitSent, kStaleUpdMedian, kStaleUpdP99,
  kStaleSMedian, kStaleSP99, kFinalGradnorm, kTermination, kStart, kReady, kFirstUpdate, kEnd, kFactorize,
  kReadPolls, kReadFresh, kReadAttempts, kReadOverlapped, kReadStale, kProgressCpu, kProgressWall, kOwnPoses,
  kNumFields
};
constexpr int kMessageChars = 256;


TerminationReason CombineTerminations(const std::vector<TerminationReason>& t) {
  for (TerminationReason r : {TerminationReason::kFailed, TerminationReason::kInterrupted})
    if (std::find(t.begin(), t.end(), r) != t.end()) return r;
  if (std::all_of(t.begin(), t.end(), [](TerminationReason r) { return r == TerminationReason::kConverged; }))
    return TerminationReason::kConverged;
  if (std::find(t.begin(), t.end(), TerminationReason::kTimeLimit) != t.end()) return TerminationReason::kTimeLimit;
  return std::find(t.begin(), t.end(), TerminationReason::kIterationLimit) != t.end() ? TerminationReason::kIterationLimit
                                                                                      : TerminationReason::kConverged;
}

std::vector<double> Record(const Agent& agent, const AgentLoopResult& loop, double factorize_s,
                           const mpi::MpiTransport& transport) {
  std::vector<double> f(kNumFields, 0.0);
  const RobotReport r = MakeRobotReport(agent.telemetry(), agent.last_gradnorm());
  f[kUpdates] = static_cast<double>(r.updates);
  f[kSent] = static_cast<double>(r.messages_sent);
  f[kReceived] = static_cast<double>(r.messages_received);
  f[kRejected] = static_cast<double>(r.messages_rejected);
  f[kBytesSent] = static_cast<double>(r.bytes_sent);
  f[kBytesReceived] = static_cast<double>(r.bytes_received);
  f[kInitSent] = static_cast<double>(r.init_messages_sent);
  f[kStaleUpdMedian] = r.staleness_updates_median;
  f[kStaleUpdP99] = r.staleness_updates_p99;
  f[kStaleSMedian] = r.staleness_s_median;
  f[kStaleSP99] = r.staleness_s_p99;
  f[kFinalGradnorm] = r.final_local_gradnorm;
  f[kTermination] = static_cast<double>(static_cast<int>(loop.termination));
  f[kStart] = loop.start_time;
  f[kReady] = loop.ready_time.value_or(std::numeric_limits<double>::quiet_NaN());
  f[kFirstUpdate] = loop.first_update_time.value_or(std::numeric_limits<double>::quiet_NaN());
  f[kEnd] = loop.end_time;
  f[kFactorize] = factorize_s;
  const mpi::SeqlockReadStats& s = transport.separator_read_stats();
  f[kReadPolls] = static_cast<double>(s.polls);
  f[kReadFresh] = static_cast<double>(s.fresh);
  f[kReadAttempts] = static_cast<double>(s.attempts);
  f[kReadOverlapped] = static_cast<double>(s.overlapped);
  f[kReadStale] = static_cast<double>(s.stale);
  f[kProgressCpu] = transport.progress().cpu_seconds();
  f[kProgressWall] = transport.progress().wall_seconds();
  f[kOwnPoses] = static_cast<double>(agent.view().own_poses.size());
  return f;
}

RobotReport ReportFrom(const double* f) {
  RobotReport r;
  r.updates = static_cast<std::uint64_t>(f[kUpdates]);
  r.messages_sent = static_cast<std::uint64_t>(f[kSent]);
  r.messages_received = static_cast<std::uint64_t>(f[kReceived]);
  r.messages_rejected = static_cast<std::uint64_t>(f[kRejected]);
  r.bytes_sent = static_cast<std::uint64_t>(f[kBytesSent]);
  r.bytes_received = static_cast<std::uint64_t>(f[kBytesReceived]);
  r.init_messages_sent = static_cast<std::uint64_t>(f[kInitSent]);
  r.staleness_updates_median = f[kStaleUpdMedian];
  r.staleness_updates_p99 = f[kStaleUpdP99];
  r.staleness_s_median = f[kStaleSMedian];
  r.staleness_s_p99 = f[kStaleSP99];
  r.final_local_gradnorm = f[kFinalGradnorm];
  return r;
}

/// Rank 0's samples of the global metrics, on its own thread.
class TraceSampler {
 public:
  TraceSampler(MpiSnapshot& snapshot, const LiftedProblem& problem, std::vector<std::vector<std::size_t>> columns,
               int r, int d, const SolveOptions& options, const ProgressCallback& progress,
               const mpi::MpiTransport& clock)
      : snapshot_(snapshot), problem_(problem), columns_(std::move(columns)), d_(d), options_(options),
        progress_(progress), clock_(clock), X_(Matrix::Zero(r, (d + 1) * static_cast<Index>(problem.num_poses()))) {
    thread_ = std::thread([this] { Run(); });
  }
  ~TraceSampler() { Stop(); }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  std::vector<TraceSample> samples;

 private:
  void Run() {
    // Sample() is true once per trace instant that every rank has published (see mpi_snapshot.h).
    double next_progress = 0.0;
    while (!stop_.load()) {
      std::uint64_t updates = 0;
      int done = 0;
      if (snapshot_.Sample(columns_, d_, &X_, &updates, &done)) {
        const double now = clock_.Now();
        const TraceSample s = EvaluateLifted(problem_, X_, now, updates);
        samples.push_back(s);
        if (progress_ && options_.progress_period > 0.0 && now >= next_progress) {
          SolveProgress p;
          p.time_s = s.time_s;
          p.updates = s.updates;
          p.lifted_cost = s.lifted_cost;
          p.gradnorm = s.gradnorm;
          p.robots_done = done;
          progress_(p);
          next_progress = now + options_.progress_period;
        }
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.001, 0.1 * options_.trace_period)));
    }
  }

  MpiSnapshot& snapshot_;
  const LiftedProblem& problem_;
  std::vector<std::vector<std::size_t>> columns_;
  int d_;
  const SolveOptions& options_;
  const ProgressCallback& progress_;
  const mpi::MpiTransport& clock_;
  Matrix X_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

SolveResult SolveMpi(MPI_Comm comm, const MpiSolveInput& input, const SolveOptions& options,
                     const MpiExecutorOptions& mpi_options, const ProgressCallback& progress,
                     const std::atomic<bool>* interrupt) {
  SolveResult result;
  result.executor = ExecutorName(ExecutorKind::kMpi);
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  if (size != options.robots)
    throw MpiUsageError("expected as many MPI ranks as robots (mpirun -np " + std::to_string(options.robots) +
                        " for --robots " + std::to_string(options.robots) + "), found " + std::to_string(size) +
                        " ranks");
  std::string error;
  if (!options.IsValid(&error)) throw InvalidInput(error);

  // This rank's robot.
  const PoseGraph* own_graph = input.robot_graph != nullptr ? input.robot_graph : input.graph;
  RobotView view;
  bool ok = own_graph != nullptr && (rank != 0 || input.graph != nullptr);
  if (!ok) error = "missing graph";
  if (ok) {
    try {
      RequireRankFits(options, own_graph->dim());
      if (input.robot_graph != nullptr) {
        view = MakeViewFromRobotGraph(*input.robot_graph, rank, size);
      } else {
        const Partition partition = PartitionGraph(*input.graph, input.graph->HasSymbolKeys() ? 0 : size);
        if (partition.num_robots != size)
          throw InvalidInput("expected --robots " + std::to_string(partition.num_robots) +
                             " (the graph's symbol keys name that many robots), found '" + std::to_string(size) + "'");
        view = MakeRobotView(*input.graph, partition, rank);
      }
    } catch (const std::exception& e) {
      ok = false;
      error = e.what();
    }
  }
  if (!AllOk(comm, ok, &error)) throw InvalidInput(error);
  const int d = own_graph->dim();

  // Team-wide step inputs and the shared lift.
  TeamStepFacts facts;
  double measured_rate = 0.0;
  Matrix lift;
  {
    double local[3] = {static_cast<double>(view.neighbours.size()), LocalGershgorinBound(view),
                       options.Rate() == 0.0 ? CoreShare(size) * MeasureStepRate(view, options, 1000.0) : 0.0};
    double team[3] = {0, 0, 0};
    MpiCallLock lock;
    CheckMpi(MPI_Allreduce(local, team, 3, MPI_DOUBLE, MPI_MAX, comm), "MPI_Allreduce (step inputs)");
    facts.robots = size;
    facts.rho = std::max(1.0, team[0]) / size;
    facts.gershgorin_bound = team[1];
    measured_rate = team[2];
    std::mt19937 rng(static_cast<std::mt19937::result_type>(options.seed));
    lift = RandomLift(options.rank, d, rng);
    CheckMpi(MPI_Bcast(lift.data(), static_cast<int>(lift.size()), MPI_DOUBLE, 0, comm), "MPI_Bcast (lift)");
  }
  ChooseStep(options, facts, /*concurrent=*/true, measured_rate, &result);
  const AgentOptions agent_options = MakeAgentOptions(options, result.step, input.warm_start != nullptr);
  result.init = InitMethodName(agent_options.init);

  const WallTimer factorize_timer;
  Agent agent(view, size, agent_options, lift);
  ok = agent.Initialize(input.warm_start, &error);
  const double factorize_s = factorize_timer.Seconds();
  if (!AllOk(comm, ok, &error)) {
    result.termination = TerminationReason::kFailed;
    result.message = error;
    return result;
  }

  // Rank 0 learns which global columns each robot's poses are (by vertex id).
  std::vector<std::vector<std::size_t>> columns(static_cast<std::size_t>(size));
  {
    std::vector<unsigned long long> ids;
    for (std::size_t i : view.own_poses) ids.push_back(own_graph->id(i));
    const int count = static_cast<int>(ids.size());
    std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
    MpiCallLock lock;
    CheckMpi(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather (pose counts)");
    int total = 0;
    for (int k = 0; k < size; ++k) {
      offsets[static_cast<std::size_t>(k)] = total;
      total += counts[static_cast<std::size_t>(k)];
    }
    std::vector<unsigned long long> all(static_cast<std::size_t>(std::max(total, 1)));
    CheckMpi(MPI_Gatherv(ids.data(), count, MPI_UNSIGNED_LONG_LONG, all.data(), counts.data(), offsets.data(),
                         MPI_UNSIGNED_LONG_LONG, 0, comm),
             "MPI_Gatherv (pose ids)");
    ok = true;
    if (rank == 0) {
      for (int k = 0; k < size && ok; ++k) {
        for (int j = 0; j < counts[static_cast<std::size_t>(k)]; ++j) {
          const long index = input.graph->IndexOf(all[static_cast<std::size_t>(offsets[static_cast<std::size_t>(k)] + j)]);
          if (index < 0) {
            ok = false;
            error = "robot " + std::to_string(k) + " owns a pose that is not in " + "the whole graph";
            break;
          }
          columns[static_cast<std::size_t>(k)].push_back(static_cast<std::size_t>(index));
        }
      }
      std::size_t owned = 0;
      for (const auto& c : columns) owned += c.size();
      if (ok && owned != input.graph->num_poses()) {
        ok = false;
        error = "the robots own " + std::to_string(owned) + " poses, the whole graph has " +
                std::to_string(input.graph->num_poses());
      }
    }
  }
  if (!AllOk(comm, ok, &error)) {
    result.termination = TerminationReason::kFailed;
    result.message = error;
    return result;
  }

  // Windows, a common clock, then the loop: no collective call until it ends.
  std::optional<LiftedProblem> problem;
  if (rank == 0) problem.emplace(*input.graph);
  const bool tracing = options.trace_period > 0.0;
  std::vector<double> record;
  std::vector<TraceSample> samples;
  Matrix X_a;
  mpi::MpiTransport transport(comm, view.neighbours, view.separators.size(), options.rank, d, mpi_options.transport,
                              std::chrono::steady_clock::now());
  MpiSnapshot snapshot(comm, agent, options.rank, tracing);
  {
    MpiCallLock lock;
    CheckMpi(MPI_Barrier(comm), "MPI_Barrier (start)");
  }
  transport.SetClockOrigin(std::chrono::steady_clock::now());
  {
    // --drop-rate: what this rank receives passes a fault injector (--latency is the transport's own).
    std::optional<FaultInjectingTransport> lossy;
    if (options.drop_rate > 0.0) lossy.emplace(transport, LossOptions(options, rank));
    IdTranslatingTransport wire(lossy ? static_cast<Transport&>(*lossy) : transport, *own_graph);
    std::unique_ptr<TraceSampler> sampler;
    if (rank == 0 && tracing)
      sampler = std::make_unique<TraceSampler>(snapshot, *problem, columns, options.rank, d, options, progress, transport);
    std::atomic<bool> stop{false};
    AgentLoopHooks hooks;
    hooks.stop = &stop;
    hooks.each_iteration = [&](double /*now*/) {
      if (interrupt != nullptr && interrupt->load(std::memory_order_relaxed) && !stop.load()) {
        transport.RequestStop();
        stop.store(true);
      }
      if (transport.peer_requested_stop()) stop.store(true);
      snapshot.MaybePublish(agent, options.trace_period);
    };
    const AgentLoopResult loop = RunAgentLoop(agent, wire, LoopOptionsFrom(options, rank, /*own_stop=*/true), hooks);
    if (loop.termination == TerminationReason::kInterrupted) transport.RequestStop();
    if (sampler) {
      sampler->Stop();
      samples = std::move(sampler->samples);
    }
    record = Record(agent, loop, factorize_s, transport);
    if (!loop.message.empty()) error = loop.message;
    agent.CopyState(&X_a);
  }

  // End: rank 0 gathers everything.
  std::vector<double> records(static_cast<std::size_t>(rank == 0 ? size * kNumFields : 1));
  std::vector<char> messages(static_cast<std::size_t>(rank == 0 ? size * kMessageChars : 1));
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  std::vector<double> values;
  {
    char mine[kMessageChars] = {};
    std::strncpy(mine, error.c_str(), kMessageChars - 1);
    const int count = static_cast<int>(X_a.size());
    MpiCallLock lock;
    CheckMpi(MPI_Gather(record.data(), kNumFields, MPI_DOUBLE, records.data(), kNumFields, MPI_DOUBLE, 0, comm),
             "MPI_Gather (reports)");
    CheckMpi(MPI_Gather(mine, kMessageChars, MPI_CHAR, messages.data(), kMessageChars, MPI_CHAR, 0, comm),
             "MPI_Gather (messages)");
    CheckMpi(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather (sizes)");
    int total = 0;
    for (int k = 0; k < size; ++k) {
      offsets[static_cast<std::size_t>(k)] = total;
      total += counts[static_cast<std::size_t>(k)];
    }
    values.resize(static_cast<std::size_t>(std::max(total, 1)));
    CheckMpi(MPI_Gatherv(X_a.data(), count, MPI_DOUBLE, values.data(), counts.data(), offsets.data(), MPI_DOUBLE, 0, comm),
             "MPI_Gatherv (poses)");
  }
  if (rank != 0) {
    result.termination = static_cast<TerminationReason>(static_cast<int>(record[kTermination]));
    result.message = error;
    result.robots = {ReportFrom(record.data())};
    return result;
  }

  std::vector<TerminationReason> terminations;
  double ready_max = 0.0, end_max = 0.0;
  const Index b = d + 1;
  Matrix X = Matrix::Zero(options.rank, b * static_cast<Index>(input.graph->num_poses()));
  mpi::SeqlockReadStats reads;
  double progress_cpu = 0.0, progress_wall = 0.0;
  for (int k = 0; k < size; ++k) {
    const double* f = records.data() + static_cast<std::size_t>(k) * kNumFields;
    result.robots.push_back(ReportFrom(f));
    const auto t = static_cast<TerminationReason>(static_cast<int>(f[kTermination]));
    terminations.push_back(t);
    const std::string message(messages.data() + static_cast<std::size_t>(k) * kMessageChars);
    if (t == TerminationReason::kFailed && result.message.empty()) result.message = message;
    ready_max = std::max(ready_max, std::isnan(f[kReady]) ? f[kEnd] : f[kReady]);
    end_max = std::max(end_max, f[kEnd]);
    result.seconds_factorize = std::max(result.seconds_factorize, f[kFactorize]);
    reads.polls += static_cast<std::uint64_t>(f[kReadPolls]);
    reads.fresh += static_cast<std::uint64_t>(f[kReadFresh]);
    reads.attempts += static_cast<std::uint64_t>(f[kReadAttempts]);
    reads.overlapped += static_cast<std::uint64_t>(f[kReadOverlapped]);
    reads.stale += static_cast<std::uint64_t>(f[kReadStale]);
    progress_cpu += f[kProgressCpu];
    progress_wall += f[kProgressWall];
    const Eigen::Map<const Matrix> X_k(values.data() + offsets[static_cast<std::size_t>(k)], options.rank,
                                        counts[static_cast<std::size_t>(k)] / std::max(1, options.rank));
    const auto& cols = columns[static_cast<std::size_t>(k)];
    for (std::size_t j = 0; j < cols.size(); ++j)
      X.middleCols(static_cast<Index>(cols[j]) * b, b) = X_k.middleCols(static_cast<Index>(j) * b, b);
  }
  result.termination = CombineTerminations(terminations);
  result.seconds_init = ready_max;
  result.seconds_optimize = std::max(0.0, end_max - ready_max);
  result.wall_seconds_optimize = result.seconds_optimize;
  for (TraceSample& s : samples) {
    s.time_s = std::max(0.0, s.time_s - ready_max);
    result.trace.push_back(s);
  }
  if (!result.trace.empty()) {
    result.initial_lifted_cost = result.trace.front().lifted_cost;
    result.initial_gradnorm = result.trace.front().gradnorm;
  }
  const Partition partition = PartitionGraph(*input.graph, input.graph->HasSymbolKeys() ? 0 : size);
  FinishResult(*input.graph, partition, *problem, X, &result);
  result.trace.push_back(EvaluateLifted(*problem, X, result.seconds_optimize, result.total_updates));
  if (result.trace.size() == 1) {
    result.initial_lifted_cost = result.trace.front().lifted_cost;
    result.initial_gradnorm = result.trace.front().gradnorm;
  }
  if (!std::isfinite(result.lifted_cost) || !std::isfinite(result.gradnorm)) {
    result.termination = TerminationReason::kFailed;
    result.message = "the iterate diverged (non-finite cost): try a smaller --step";
  }
  {
    char line[400];
    std::snprintf(line, sizeof(line),
                  "mpi: %d ranks, %s; separator reads %llu polls, %llu fresh, %.3f slot reads per fresh copy, "
                  "%llu overlapped a write, %llu kept stale; progress thread %.2f%% of a core per rank",
                  size, mpi::ThreadLevelName(mpi::ProvidedThreadLevel()).c_str(),
                  static_cast<unsigned long long>(reads.polls), static_cast<unsigned long long>(reads.fresh),
                  reads.fresh > 0 ? static_cast<double>(reads.attempts) / static_cast<double>(reads.fresh) : 0.0,
                  static_cast<unsigned long long>(reads.overlapped), static_cast<unsigned long long>(reads.stale),
                  progress_wall > 0.0 ? 100.0 * progress_cpu / progress_wall : 0.0);
    Log(LogLevel::kSummary, line);
  }
  return result;
}

}  // namespace asapp
