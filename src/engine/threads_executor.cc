// The `threads` executor: one thread per robot with real clocks (see executors.h).
#include <algorithm>
#include <thread>

#include "asapp/engine/agent_loop.h"
#include "engine/agent_setup.h"
#include "asapp/transport/fault_injection.h"
#include "engine/executors_internal.h"
#include "asapp/transport/in_process_network.h"
#include "engine/team_refine.h"

namespace asapp {

void RunThreads(Team& team, const SolveOptions& options, const ProgressCallback& progress,
                const std::atomic<bool>* interrupt, SolveResult* result) {
  const int n = team.size();
  InProcessNetworkOptions net_options;
  net_options.latency = options.latency;
  net_options.coalesce = true;  // robots read only the newest separators of each neighbour
  InProcessNetwork network(team.NeighbourLists(), net_options);
  std::vector<std::unique_ptr<Transport>> lossy;  // --drop-rate: the network's endpoints, behind ...
  std::vector<std::unique_ptr<Transport>> endpoints;  // ... a fault injector each
  for (int a = 0; a < n; ++a) {
    endpoints.push_back(network.Endpoint(a));
    if (options.drop_rate > 0.0) {
      lossy.push_back(std::move(endpoints.back()));
      endpoints.back() = std::make_unique<FaultInjectingTransport>(*lossy.back(), LossOptions(options, a));
    }
  }
  std::atomic<std::uint64_t> team_updates{0};
  std::atomic<bool> stop{false};
  const WallTimer timer;
  if (options.RefineInRounds()) {
    const auto refined =
        RefineInRounds(team, options, [&timer](std::uint64_t) { return timer.Seconds(); }, progress, interrupt, result);
    // A robust run goes on after a converged refinement: it solved the plain problem, the
    // robots' GNC stages (their own schedule, in the asynchronous loop) come next.
    if (RoundsEndTheRun(refined, options)) {
      result->termination = *refined;
      result->seconds_optimize = timer.Seconds();
      result->wall_seconds_optimize = result->seconds_optimize;
      result->trace.push_back(team.Evaluate(team.Snapshot(), result->seconds_optimize, 0));
      return;
    }
  }
  AgentLoopHooks hooks;
  hooks.stop = &stop;
  hooks.team_updates = &team_updates;
  std::vector<std::thread> threads;
  for (int a = 0; a < n; ++a) {
    Transport* endpoint = endpoints[static_cast<std::size_t>(a)].get();
    Agent* agent = &team.agent(a);
    const AgentLoopOptions loop = LoopOptionsFrom(options, a, /*own_stop=*/false);
    threads.emplace_back([agent, endpoint, loop, &hooks] { RunAgentLoop(*agent, *endpoint, loop, hooks); });
  }

  // Monitor: trace samples, progress, termination.
  result->termination = TerminationReason::kTimeLimit;
  double next_progress = 0.0;
  double next_trace = 0.0;
  for (;;) {
    const double now = timer.Seconds();
    if (now >= next_trace) {
      const TraceSample s = team.Evaluate(team.Snapshot(), now, team_updates.load());
      result->trace.push_back(s);
      if (progress && options.progress_period > 0.0 && now >= next_progress) {
        progress(MakeProgress(team, s));
        next_progress = now + options.progress_period;
      }
      next_trace += options.trace_period;
    }
    if (const auto stop_reason = StopReason(team, options, interrupt)) {
      result->termination = *stop_reason;
      break;
    }
    if (now >= options.time_limit) break;
    const double wake = std::min({next_trace, options.time_limit, now + 0.005});
    std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, wake - timer.Seconds())));
  }
  stop.store(true);
  for (std::thread& t : threads) t.join();
  result->seconds_optimize = timer.Seconds();
  result->wall_seconds_optimize = result->seconds_optimize;
  result->trace.push_back(team.Evaluate(team.Snapshot(), result->seconds_optimize, team_updates.load()));
}

}  // namespace asapp
