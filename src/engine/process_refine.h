/// \file
/// --refine rtr in a process executor (one robot per MPI rank or LCM process): once the whole team is initialised
/// (each robot's first loop ends at AgentLoopOptions::stop_when_team_ready), every robot runs the
/// Riemannian trust-region method on its own block in lockstep with the others over the
/// executor's CertificateLink (solver/robot_objective.h: separator exchanges and identical team
/// sums), the same iteration as the in-process refinement (engine/team_refine.h); then its loop
/// goes on from the refined block. Stops that only one robot could see (its clock at the time
/// limit, Ctrl-C) are agreed by a team maximum after every step, so no robot leaves the others
/// waiting. docs/REFINEMENT.md. Internal to the engine.
#ifndef ASAPP_ENGINE_PROCESS_REFINE_H_
#define ASAPP_ENGINE_PROCESS_REFINE_H_

#include <functional>

#include "asapp/agent/agent.h"
#include "asapp/engine/agent_loop.h"
#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "engine/process_team.h"

namespace asapp {

/// What RunProcessRobot does with --refine rtr after the first loop (which ended at the team's
/// meeting, AgentLoopOptions::stop_when_team_ready; every robot of the team calls it at once):
/// the rounds (see file comment; a team that cannot refine, i.e. a robot not initialised, a failed
/// factorization or a link error, leaves every agent as it was and says why in the report's
/// termination), then the loop again on a reopened transport from the refined blocks with what is
/// left of the time limit (`elapsed`: seconds since the first loop began), unless the rounds end
/// the run (RoundsEndTheRun). Every robot takes the same branch (each is decided by team sums).
/// `own_graph` is the graph the agent's view was cut from (its ids name the poses when the GNC
/// stages run in the rounds, engine/process_gnc_rounds.h). *loop becomes the run's loop result
/// (its times spanning both loops); *report the rounds' (the same on every robot but
/// robot_gradnorm). False with *error when the transport could not reopen.
bool RefineThenLoop(TeamCollectives& team, Agent& agent, const PoseGraph& own_graph, const SolveOptions& options,
                    const std::function<double()>& elapsed, const AgentLoopHooks& hooks, Transport& wire,
                    AgentLoopResult* loop, RefineReport* report, std::string* error);

}  // namespace asapp

#endif  // ASAPP_ENGINE_PROCESS_REFINE_H_
