/// \file
/// RunAgentLoop: one robot's life in real time on any Transport, the loop of every concurrent
/// executor (a thread of `threads`, an MPI rank, an LCM process): advance the robot's driver
/// (engine/robot_driver.h: what is due, and when) and sleep until the wake-up it returns. It
/// never waits for a peer.
#ifndef ASAPP_ENGINE_AGENT_LOOP_H_
#define ASAPP_ENGINE_AGENT_LOOP_H_

#include "asapp/engine/robot_driver.h"

namespace asapp {

/// See file comment. The agent must be Initialize()d.
AgentLoopResult RunAgentLoop(Agent& agent, Transport& transport, const AgentLoopOptions& options,
                             const AgentLoopHooks& hooks = {});

}  // namespace asapp

#endif  // ASAPP_ENGINE_AGENT_LOOP_H_
