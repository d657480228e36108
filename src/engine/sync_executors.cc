// Synchronous baselines (Jacobi rounds, round-robin RBCD) over the same Team (see sync_executors.h).
#include "asapp/engine/sync_executors.h"

#include <algorithm>
#include <cmath>

#include "asapp/common/errors.h"
#include "engine/agent_setup.h"
#include "engine/executors_internal.h"

namespace asapp {
namespace {

/// Collects the separators published in one round; Deliver hands them to the senders' neighbours.
class RoundWire : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { pending_.push_back(m); }
  void PublishStatus(const StatusMessage&) override {}
  void Poll(MessageHandler&) override {}
  double Now() const override { return 0.0; }

  void Publish(Team& team, int robot, double now, std::uint64_t stamp) {
    const std::size_t before = pending_.size();
    team.agent(robot).PublishSeparators(*this, now, stamp);
    if (pending_.size() > before) senders_.push_back(robot);
  }
  void Deliver(Team& team) {
    for (std::size_t k = 0; k < pending_.size(); ++k)
      for (int to : team.views()[static_cast<std::size_t>(senders_[k])].neighbours) team.agent(to).OnSeparators(pending_[k]);
    pending_.clear();
    senders_.clear();
  }

 private:
  std::vector<SeparatorMessage> pending_;
  std::vector<int> senders_;
};

bool AllBelow(Team& team, double tol) {
  for (int a = 0; a < team.size(); ++a)
    if (!(team.agent(a).fresh_gradnorm() < tol)) return false;  // Jacobi: not the 100th update's on one snapshot
  return true;
}

void RunRounds(Team& team, const SolveOptions& options, const SyncOptions& sync, const ProgressCallback& progress,
               const std::atomic<bool>* interrupt, SolveResult* result) {
  const int n = team.size();
  const double round_s = SyncRoundSeconds(sync, options);
  const int per_round = SyncUpdatesPerRound(sync, options);
  const WallTimer wall;
  RoundWire wire;
  std::uint64_t updates = 0, round = 0;
  double next_trace = 0.0, next_progress = 0.0, now = 0.0;
  result->termination = TerminationReason::kTimeLimit;
  auto sample = [&](bool force) {
    if (!force && now < next_trace) return;
    const TraceSample s = team.Evaluate(team.Snapshot(), now, updates);
    result->trace.push_back(s);
    next_trace = now + options.trace_period;
    if (progress && options.progress_period > 0.0 && now >= next_progress) {
      progress(MakeProgress(team, s));
      next_progress = now + options.progress_period;
    }
  };
  sample(true);
  // Rounds while the next one ends within the limit (tolerance for accumulated rounding).
  while (static_cast<double>(round + 1) * round_s <= options.time_limit * (1.0 + 1e-12)) {
    const int first = sync.scheme == SyncScheme::kJacobi ? 0 : static_cast<int>(round % static_cast<std::uint64_t>(n));
    const int last = sync.scheme == SyncScheme::kJacobi ? n : first + 1;
    for (int a = first; a < last; ++a) {
      Agent& agent = team.agent(a);
      for (int k = 0; k < per_round; ++k) {
        if (options.max_updates > 0 && agent.updates() >= options.max_updates) break;
        agent.Update(now, updates + 1);
        ++updates;
      }
    }
    ++round;
    now = static_cast<double>(round) * round_s;
    for (int a = first; a < last; ++a) wire.Publish(team, a, now, updates);
    wire.Deliver(team);
    sample(false);
    if (AllBelow(team, options.LocalGradTol())) {
      result->termination = TerminationReason::kConverged;
      break;
    }
    if (options.max_updates > 0 && AllReachedLimit(team, options.max_updates)) {
      result->termination = TerminationReason::kIterationLimit;
      break;
    }
    if (interrupt != nullptr && interrupt->load()) {
      result->termination = TerminationReason::kInterrupted;
      break;
    }
    if (!std::isfinite(result->trace.back().lifted_cost)) break;
  }
  result->seconds_optimize = now;
  result->wall_seconds_optimize = wall.Seconds();
  if (result->trace.back().time_s < now) sample(true);
}

}  // namespace

std::string SyncSchemeName(SyncScheme scheme) { return scheme == SyncScheme::kJacobi ? "jacobi" : "rbcd"; }

std::optional<SyncScheme> ParseSyncScheme(const std::string& name) {
  if (name == "jacobi") return SyncScheme::kJacobi;
  if (name == "rbcd") return SyncScheme::kRbcd;
  return std::nullopt;
}

bool SyncOptions::IsValid(std::string* error) const {
  if (!(round_seconds >= 0.0) || !std::isfinite(round_seconds)) {
    *error = "expected a round length >= 0 s, found '" + std::to_string(round_seconds) + "'";
    return false;
  }
  if (updates_per_round < 0) {
    *error = "expected updates per round >= 0, found '" + std::to_string(updates_per_round) + "'";
    return false;
  }
  return true;
}

double SyncRoundSeconds(const SyncOptions& sync, const SolveOptions& options) {
  if (sync.round_seconds > 0.0) return sync.round_seconds;
  return std::max(1.0 / options.Rate(), options.comm_period) + options.latency;
}

int SyncUpdatesPerRound(const SyncOptions& sync, const SolveOptions& options) {
  if (sync.updates_per_round > 0) return sync.updates_per_round;
  const double compute_s = std::max(0.0, SyncRoundSeconds(sync, options) - options.latency);
  return std::max(1, static_cast<int>(std::floor(compute_s * options.Rate() + 1e-9)));
}

SolveResult SolveSynchronous(const PoseGraph& graph, const SolveOptions& options, const SyncOptions& sync,
                             const Poses* warm_start, const ProgressCallback& progress,
                             const std::atomic<bool>* interrupt) {
  SolveResult result;
  result.executor = SyncSchemeName(sync.scheme);
  std::string error;
  if (!options.IsValid(&error) || !sync.IsValid(&error)) throw InvalidInput(error);
  if (!(options.Rate() > 0.0)) throw InvalidInput("a synchronous schedule needs --rate > 0 (its round clock)");
  RequireRankFits(options, graph.dim());
  const Partition partition = PartitionGraph(graph, graph.HasSymbolKeys() ? 0 : options.robots);
  Team team(graph, partition, options, warm_start);
  if (!team.Prepare(false, 0.0, &result)) return result;
  if (!team.InitialiseByRounds(&result)) return result;
  RunRounds(team, options, sync, progress, interrupt, &result);
  team.Finish(team.Snapshot(), &result);
  if (!std::isfinite(result.lifted_cost) || !std::isfinite(result.gradnorm)) {
    result.termination = TerminationReason::kFailed;
    result.message = "the iterate diverged (non-finite cost): try a smaller step";
  }
  return result;
}

}  // namespace asapp
