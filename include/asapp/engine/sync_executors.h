/// \file
/// Synchronous baselines of a distributed solve, for comparison with the asynchronous executors
/// (`asapp bench`). Same team, same agents, same update rules; only the schedule differs.
///
/// - Jacobi: in every round each robot runs `updates_per_round` local updates against the same
///   snapshot of its neighbours' separators (the one of the last exchange), then every robot
///   publishes and all messages are delivered before the next round.
/// - RBCD (round-robin block-coordinate descent, dpgo's default schedule): in round k only robot
///   k mod N updates (`updates_per_round` times), then it publishes to its neighbours.
///
/// Time axis: rounds are counted and converted to seconds with one fixed round length,
/// round_seconds = max(1 / rate_hz, comm_period) + latency unless given: a round ends at the next
/// exchange, an exchange cannot come sooner than the communication schedule allows, and an update
/// takes 1 / rate_hz. With updates_per_round = 0 a round holds max(1, floor(rate_hz *
/// (round_seconds - latency))) updates, so the compute budget per second equals the asynchronous
/// run's at the same rate. The trace is sampled at the first round boundary after each trace period.
#ifndef ASAPP_ENGINE_SYNC_EXECUTORS_H_
#define ASAPP_ENGINE_SYNC_EXECUTORS_H_

#include <atomic>
#include <optional>
#include <string>

#include "asapp/engine/executors.h"

namespace asapp {

/// Which synchronous schedule runs the team.
enum class SyncScheme {
  kJacobi,  ///< every robot per round, from the same snapshot
  kRbcd,    ///< one robot per round, round-robin
};

/// "jacobi" or "rbcd"; and back (nullopt for an unknown name).
std::string SyncSchemeName(SyncScheme scheme);
std::optional<SyncScheme> ParseSyncScheme(const std::string& name);

/// Schedule of a synchronous run (see file comment for the defaults).
struct SyncOptions {
  SyncScheme scheme = SyncScheme::kJacobi;
  double round_seconds = 0.0;  ///< 0 = max(1 / rate_hz, comm_period) + latency
  int updates_per_round = 0;   ///< local updates of an active robot per round; 0 = from the rate

  /// False with a reason when a value is out of range.
  bool IsValid(std::string* error) const;
};

/// Round length and updates per round that `sync` resolves to under `options`.
double SyncRoundSeconds(const SyncOptions& sync, const SolveOptions& options);
int SyncUpdatesPerRound(const SyncOptions& sync, const SolveOptions& options);

/// Runs the team under a synchronous schedule. Uses from `options`: robots, rank, init, step,
/// precondition, safeguard, local_solver, rtr_iterations, rate_hz (> 0), comm_period, latency,
/// time_limit (seconds of the round clock), max_updates, grad_tol (every robot's latest local
/// gradnorm below it ends the run), trace_period, seed, progress_period. Ignores the executor.
/// result.executor is "jacobi" or "rbcd"; trace updates count team updates.
SolveResult SolveSynchronous(const PoseGraph& graph, const SolveOptions& options, const SyncOptions& sync,
                             const Poses* warm_start, const ProgressCallback& progress = {},
                             const std::atomic<bool>* interrupt = nullptr);

}  // namespace asapp

#endif  // ASAPP_ENGINE_SYNC_EXECUTORS_H_
