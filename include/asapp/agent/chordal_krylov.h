/// \file
/// SolveChordalByKrylov: the team's distributed chordal initialisation in Krylov mode
/// (agent/distributed_chordal.h): each stage's system solved by block-Jacobi-preconditioned
/// conjugate gradients in synchronous rounds. Per iteration every robot sends its neighbours the
/// separator values of the search direction and contributes two local inner products to sums over
/// the team; nothing else leaves a robot. The in-process executors run it with the robots side by
/// side (the sums are plain additions); the process executors run the same calls over a
/// CertificateLink (SolveChordalOverLink), one robot per process.
#ifndef ASAPP_AGENT_CHORDAL_KRYLOV_H_
#define ASAPP_AGENT_CHORDAL_KRYLOV_H_

#include <cstdint>
#include <vector>

#include "asapp/agent/distributed_chordal.h"
#include "asapp/graph/partition.h"

namespace asapp {

class CertificateLink;

/// When a stage stops.
struct ChordalKrylovOptions {
  /// ||r|| <= relative_tol ||r_0|| over the team (r = b - A x, the stage's residual).
  double relative_tol = 1e-8;
  int max_iterations = 10000;  ///< Per stage, a safety bound (CG needs far fewer in exact arithmetic).
};

/// What it did.
struct ChordalKrylovStats {
  int iterations[2] = {0, 0};              ///< Per stage (rotations, translations).
  double relative_residual[2] = {0.0, 0.0};  ///< ||r|| / ||r_0|| at the end of each stage.
  int exchanges = 0;                       ///< Rounds of separator exchange.
  /// Per robot (parts order): messages it sent (one per neighbour per exchange) and their
  /// payload bytes (d x (d+1) doubles per separator pose).
  std::vector<std::uint64_t> messages_sent, bytes_sent;
};

/// Runs both stages on `parts` (robot a's part is parts[a], cut from views[a]; all in stage 1 and
/// started from the team frame). Afterwards every part is finished.
ChordalKrylovStats SolveChordalByKrylov(const std::vector<DistributedChordal*>& parts,
                                        const std::vector<const RobotView*>& views,
                                        const ChordalKrylovOptions& options = {});

/// The same solve for the one robot of this process: `part` (robot view.robot's, in stage 1 and
/// not stepped by Jacobi), its neighbours reached through `link`. Every robot of the team must
/// call it at once (the link's exchanges and sums pair up in order). Stats: this robot's
/// messages and bytes (one entry each). Throws what the link throws when a peer is lost.
ChordalKrylovStats SolveChordalOverLink(DistributedChordal& part, const RobotView& view, CertificateLink& link,
                                        const ChordalKrylovOptions& options = {});

}  // namespace asapp

#endif  // ASAPP_AGENT_CHORDAL_KRYLOV_H_
