/// \file
/// The in-process executors of a distributed solve (docs/DESIGN.md "Executors").
///
/// - RunSimulated (`sim`): one thread, virtual time. Each robot's Poisson clock (rate lambda),
///   its publications (every comm-period, with a random phase; after every update when the
///   period is 0) and each message's in-flight latency are events of one queue, processed in time
///   order (ties by creation order); compute time is not modelled. All randomness comes from one
///   generator seeded with --seed, so a seed fixes the whole run (byte-identical traces).
/// - RunThreads (`threads`): one thread per robot with real clocks over an InProcessNetwork; the
///   calling thread samples the global metrics every trace period, prints progress, and stops the
///   team on convergence, the time limit, the update limit or an interrupt.
/// Both run the same Agent code; both initialise in the synchronous rounds of Team (--init).
#ifndef ASAPP_ENGINE_EXECUTORS_H_
#define ASAPP_ENGINE_EXECUTORS_H_

#include <atomic>
#include <functional>

#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Receives progress every options.progress_period seconds (of the executor's clock).
using ProgressCallback = std::function<void(const SolveProgress&)>;

/// Runs a solve with the executor named in options (sim or threads). `warm_start` (global order)
/// may be null. `interrupt` (may be null) stops the run when set; the result is still complete.
/// Never throws for numerical trouble: result.termination says what happened.
SolveResult SolveInProcess(const PoseGraph& graph, const SolveOptions& options, const Poses* warm_start,
                           const ProgressCallback& progress = {}, const std::atomic<bool>* interrupt = nullptr);

}  // namespace asapp

#endif  // ASAPP_ENGINE_EXECUTORS_H_
