/// \file
/// What crosses the transport seam (docs/DESIGN.md "Layers"): a robot's separator poses and a small
/// status record. Nothing else leaves a robot while it optimises; in particular private poses never
/// appear in a SeparatorMessage.
#ifndef ASAPP_TRANSPORT_MESSAGES_H_
#define ASAPP_TRANSPORT_MESSAGES_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "asapp/common/types.h"

namespace asapp {

/// What the values of a separator message are.
enum class SeparatorPhase : std::int8_t {
  kLifted = 0,            ///< lifted optimisation values [Y p]
  kChordalRotations = 1,  ///< distributed chordal start, rotations being solved ([R t], top d rows)
  kChordalFinal = 2,      ///< distributed chordal start, rotations final (translations being solved)
};
/// The phase of a wire code (0, 1, 2); nullopt for any other.
inline std::optional<SeparatorPhase> SeparatorPhaseFromCode(std::int64_t code) {
  if (code < 0 || code > 2) return std::nullopt;
  return static_cast<SeparatorPhase>(code);
}
/// The wire code of a phase.
inline int SeparatorPhaseCode(SeparatorPhase phase) { return static_cast<int>(phase); }

/// The weight of one inter-robot edge, set by its owner (the lower robot id of its two ends) under
/// --robust gnc-tls (agent/robust_weights.h). The edge is named by its endpoints' global pose
/// indices; the n-th entry for a pair (i, j) is the n-th edge between them in input order.
struct EdgeWeight {
  std::uint64_t i = 0, j = 0;  ///< Endpoints, as in the graph (i the measurement's origin).
  double weight = 1.0;         ///< In [0, 1].
};

/// A robot's public (separator) poses in the lifted space, stamped for staleness bookkeeping.
struct SeparatorMessage {
  int robot = -1;                 ///< Sender.
  std::uint64_t sequence = 0;     ///< Sender's publication counter; receivers keep the newest.
  double send_time = 0.0;         ///< Sender's clock when sent (seconds, executor clock).
  std::uint64_t iteration = 0;    ///< Sender's update count when the values were taken.
  std::uint64_t global_stamp = 0; ///< In-process executors: team update count at send (else 0).
  bool aligned = true;            ///< Values are in the team frame (initialisation finished).
  SeparatorPhase phase = SeparatorPhase::kLifted;  ///< See SeparatorPhase (agent/distributed_chordal.h).
  int tree_depth = 0;             ///< Spanning tree: hops from robot 0 of the sender's join (0..robots-1).
  int d = 0;                      ///< Pose dimension.
  int r = 0;                      ///< Relaxation rank.
  std::vector<std::uint64_t> poses;  ///< Global pose indices, one per (d+1)-column block.
  Matrix values;                  ///< r x (d+1)k lifted blocks [Y p], in `poses` order.
  /// Robust runs: the sender's weights of the shared edges it owns (empty otherwise).
  std::vector<EdgeWeight> edge_weights;

  /// Approximate wire size in bytes (header + ids + values), for telemetry.
  std::size_t ByteSize() const {
    return 64 + poses.size() * sizeof(std::uint64_t) + static_cast<std::size_t>(values.size()) * sizeof(double) +
           edge_weights.size() * sizeof(EdgeWeight);
  }
};

/// A robot's progress record, for the distributed termination test.
struct StatusMessage {
  int robot = -1;               ///< Sender.
  std::uint64_t sequence = 0;   ///< Sender's status counter; receivers keep the newest.
  double send_time = 0.0;       ///< Sender's clock when sent.
  std::uint64_t iteration = 0;  ///< Updates done so far.
  double gradnorm = 0.0;        ///< Latest local Riemannian gradient norm (inf before the first).
  bool ready = false;           ///< Initialised and optimising.
  bool done = false;            ///< The sender concluded that the team converged.
  /// Robust runs: the sender's own edge weights are final (its GNC ended); always true otherwise.
  bool settled = true;
  /// Robust runs: the largest r2 of the sender's own candidate edges at the end of its plain stage
  /// (stage 0), from which every robot takes the team's mu0; negative until then.
  double gnc_max_r2 = -1.0;
  /// Robust runs: the sender's GNC stage (0: plain weights).
  int gnc_stage = 0;

  std::size_t ByteSize() const { return 48; }
};

}  // namespace asapp

#endif  // ASAPP_TRANSPORT_MESSAGES_H_
