// The `threads` executor: one thread per robot with real clocks (see executors.h).
#include <algorithm>
#include <random>
#include <thread>

#include "asapp/engine/executors_internal.h"
#include "asapp/transport/in_process_network.h"

namespace asapp {
namespace {

/// One robot's loop: poll, publish when due, update on its Poisson clock. Never waits for a peer.
void RobotLoop(Agent& agent, Transport& transport, const SolveOptions& options, std::atomic<std::uint64_t>& team_updates,
               const std::atomic<bool>& stop) {
  std::mt19937_64 rng(options.seed * 1000003ULL + static_cast<std::uint64_t>(agent.robot()));
  std::exponential_distribution<double> interval(options.rate_hz > 0.0 ? options.rate_hz : 1.0);
  double next_publish = transport.Now(), next_status = next_publish, next_tick = next_publish;
  while (!stop.load(std::memory_order_relaxed)) {
    const double now = transport.Now();
    transport.Poll(agent);
    if (options.comm_period > 0.0 && now >= next_publish) {
      agent.PublishSeparators(transport, now, team_updates.load(std::memory_order_relaxed));
      next_publish = std::max(next_publish + options.comm_period, now);
    }
    if (now >= next_status) {
      agent.PublishStatus(transport, now);
      next_status = now + options.status_period;
    }
    const bool limit = options.max_updates > 0 && agent.updates() >= options.max_updates;
    if (agent.done() || limit) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    agent.Update(now, team_updates.fetch_add(1, std::memory_order_relaxed) + 1);
    if (options.comm_period == 0.0) agent.PublishSeparators(transport, transport.Now(), team_updates.load(std::memory_order_relaxed));
    if (options.rate_hz > 0.0) {
      next_tick += interval(rng);
      const double wait = next_tick - transport.Now();
      if (wait > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    }
  }
}

}  // namespace

void RunThreads(Team& team, const SolveOptions& options, const ProgressCallback& progress,
                const std::atomic<bool>* interrupt, SolveResult* result) {
  const int n = team.size();
  InProcessNetworkOptions net_options;
  net_options.latency = options.latency;
  InProcessNetwork network(team.NeighbourLists(), net_options);
  std::vector<std::unique_ptr<Transport>> endpoints;
  for (int a = 0; a < n; ++a) endpoints.push_back(network.Endpoint(a));
  std::atomic<std::uint64_t> team_updates{0};
  std::atomic<bool> stop{false};
  const WallTimer timer;
  std::vector<std::thread> threads;
  for (int a = 0; a < n; ++a)
    threads.emplace_back(RobotLoop, std::ref(team.agent(a)), std::ref(*endpoints[static_cast<std::size_t>(a)]),
                         std::cref(options), std::ref(team_updates), std::cref(stop));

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
