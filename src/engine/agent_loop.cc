#include "asapp/engine/agent_loop.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace asapp {

AgentLoopResult RunAgentLoop(Agent& agent, Transport& transport, const AgentLoopOptions& options,
                             const AgentLoopHooks& hooks) {
  RobotDriver driver(agent, transport, options, hooks);
  while (!driver.finished()) {
    const double wake = driver.Advance(transport.Now());
    const double wait = wake - transport.Now();
    if (driver.finished() || !(wait > 0.0)) continue;
    // A stop request must not wait for a long sleep (a slow clock, a straggler's idle time).
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait, 0.05)));
  }
  return driver.result();
}

}  // namespace asapp
