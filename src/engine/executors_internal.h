/// \file
/// Shared pieces of the in-process executors (not part of the public API).
#ifndef ASAPP_ENGINE_EXECUTORS_INTERNAL_H_
#define ASAPP_ENGINE_EXECUTORS_INTERNAL_H_

#include <chrono>
#include <optional>

#include "asapp/engine/executors.h"
#include "engine/team.h"

namespace asapp {

/// Seconds since construction, steady clock.
class WallTimer {
 public:
  WallTimer() : start_(std::chrono::steady_clock::now()) {}
  double Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// Every agent concluded that the team converged.
bool AllDone(Team& team);
/// Every agent did at least `limit` updates.
bool AllReachedLimit(Team& team, std::uint64_t limit);
/// Why the team should stop now (converged, update limit, interrupt), or nullopt to go on. The time
/// limit is the executors' own business (virtual or wall clock).
std::optional<TerminationReason> StopReason(Team& team, const SolveOptions& options, const std::atomic<bool>* interrupt);
/// Progress record from a trace sample.
SolveProgress MakeProgress(Team& team, const TraceSample& s);

/// The `sim` executor (see executors.h). Team must be prepared and initialised.
void RunSimulated(Team& team, const SolveOptions& options, const ProgressCallback& progress,
                  const std::atomic<bool>* interrupt, SolveResult* result);
/// The `threads` executor (see executors.h). Team must be prepared and initialised.
void RunThreads(Team& team, const SolveOptions& options, const ProgressCallback& progress,
                const std::atomic<bool>* interrupt, SolveResult* result);

}  // namespace asapp

#endif  // ASAPP_ENGINE_EXECUTORS_INTERNAL_H_
