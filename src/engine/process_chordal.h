/// \file
/// The distributed chordal start in Krylov mode in a process executor (one robot per MPI rank):
/// before the first loop, every robot runs the team's conjugate gradients on its own part over
/// the executor's CertificateLink (agent/chordal_krylov.h SolveChordalOverLink: one separator
/// exchange and one or two team sums per iteration), from its own frame's estimate; no spanning
/// tree first (the solve's answer is in the team frame whatever the start; in-process runs from
/// the tree and from the own frames end at the same gaps in about the same rounds: docs/DESIGN.md
/// "Initialisation"). The loop then starts with every robot initialised. Internal to the engine.
#ifndef ASAPP_ENGINE_PROCESS_CHORDAL_H_
#define ASAPP_ENGINE_PROCESS_CHORDAL_H_

#include <string>

#include "asapp/agent/agent.h"
#include "asapp/engine/solve_options.h"
#include "engine/process_team.h"

namespace asapp {

/// Whether a process robot starts by the chordal rounds: --init chordal without a warm start,
/// --chordal-solver auto or krylov, on mpi (lcm's link works over a lossy network: not yet).
bool ChordalInRounds(const SolveOptions& options, bool warm_start);

/// Every robot of the team calls it at once, before its first loop. When the whole team can (one
/// team maximum: every robot's chordal part untouched, the link open), solves the chordal
/// relaxation over the link and hands the agent its estimate (phase kOptimising); otherwise
/// leaves the agent as it was for the loop's Jacobi steps. *seconds: the wall time it took.
/// False with *error when the link failed in the middle (a peer lost: the team cannot go on).
bool RunChordalOverLink(TeamCollectives& team, Agent& agent, double* seconds, std::string* error);

}  // namespace asapp

#endif  // ASAPP_ENGINE_PROCESS_CHORDAL_H_
