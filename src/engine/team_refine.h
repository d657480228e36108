/// \file
/// RefineInRounds: the in-process team runs the Riemannian trust-region method over the whole
/// team in synchronous rounds (solver/team_objective.h) from its start, before the asynchronous
/// loop. Every robot keeps its own poses; per round it sends its neighbours separator values
/// (of the iterate or of a tCG direction) and adds its share to team sums. The trace, progress,
/// time limit and Ctrl-C work as in the loop. docs/REFINEMENT.md.
#ifndef ASAPP_ENGINE_TEAM_REFINE_H_
#define ASAPP_ENGINE_TEAM_REFINE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asapp/engine/executors.h"
#include "asapp/solver/riemannian_trust_region.h"
#include "engine/team.h"

namespace asapp {

class TeamObjective;

/// The team's objective over the agents' problems and views (robust runs: the views with the
/// edges at their current weights, kept in `views`, which must outlive it), factorized with the
/// agents' delta on as many workers as the machine has cores (the rounds run while the robots'
/// threads rest); null with the reason when a factorization fails.
std::unique_ptr<TeamObjective> MakeTeamObjective(Team& team, std::vector<RobotView>* views, std::string* message);
/// The agents' states side by side in `objective`'s layout (rank rows), and back.
Matrix GatherTeamVector(Team& team, const TeamObjective& objective, int rank);
void ScatterTeamVector(const Matrix& X, const TeamObjective& objective, Team& team);

/// Runs the refinement on an initialised team; each robot's state holds its result afterwards
/// and every neighbour cache its neighbours' new separators. `clock` gives the executor's seconds
/// (the trace's time axis) after a number of exchange rounds: wall-clock time on threads, a
/// virtual time per round in sim (RoundSeconds). Returns the termination when the run should end
/// here (converged at --grad-tol, interrupted, time limit), or nullopt when the asynchronous loop
/// should go on.
using RoundClock = std::function<double(std::uint64_t exchanges)>;
std::optional<TerminationReason> RefineInRounds(Team& team, const SolveOptions& options, const RoundClock& clock,
                                                const ProgressCallback& progress, const std::atomic<bool>* interrupt,
                                                SolveResult* result);

/// The rounds' trust-region options, the same in process and across processes: at most 1000
/// tCG iterations per step (trace and progress are looked at between steps; stops inside them
/// too, through time_limit_s and tcg_stop), 1000 steps, the gradient norm
/// RefineGradTol as the only target (no scale-free decrement stop before it).
RtrOptions RefineRtrOptions(const SolveOptions& options);

/// Whether the rounds' outcome ends the run: a stop (time limit, interrupt), or convergence with
/// no GNC stage due (robust runs go on to theirs in the loop). nullopt: the loop goes on.
bool RoundsEndTheRun(const std::optional<TerminationReason>& outcome, const SolveOptions& options);
/// A robust run's report of where its stages ran and what the rounds' calibration found
/// (RobustReport::stages_in and the calibration fields, from result->refine): every executor.
void ReportRobustStages(const SolveOptions& options, SolveResult* result);

/// The sim executor's virtual duration of one exchange round: one update period (1 / rate: each
/// robot computes its share, as in an update) plus --latency (the separators' flight).
double RoundSeconds(const SolveOptions& options);

}  // namespace asapp

#endif  // ASAPP_ENGINE_TEAM_REFINE_H_
