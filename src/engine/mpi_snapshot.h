// MpiSnapshot: the evaluation window of the mpi executor (docs/INTERFACES.md "Privacy": global
// metrics are an evaluation feature). Each rank's block holds [updates, done, grid, X_a]; the
// owner refreshes it at the instants of a grid on the system clock (one per trace period, the
// clock shared by the ranks of one host and NTP-close across hosts) once its robot is ready, and
// rank 0 assembles one global X for trace.csv and progress lines from the blocks of one instant.
// Mixing states taken up to a period apart (each rank on its own phase) would inflate the team
// gradnorm of a moving team.
// Uses the same seqlock window as the separators, so each block is consistent.
#ifndef ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_
#define ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "asapp/agent/agent.h"
#include "transport/mpi/seqlock_window.h"

namespace asapp {

class MpiSnapshot {
 public:
  /// Collective. `enabled` false allocates empty blocks (no tracing).
  MpiSnapshot(MPI_Comm comm, const Agent& agent, int r, bool enabled);

  /// Owner: copies the agent's state into its block at the first call after each instant of the
  /// system-clock grid of spacing `period`.
  void MaybePublish(const Agent& agent, double period);

  /// Rank 0: reads every block. True (and X filled) when every block holds the same instant, one
  /// not sampled before; or, once some robot is kMixedAfter instants behind the newest (stopped,
  /// or descheduled for long), each block's newest state. False until every robot published
  /// once. `columns[k]` holds robot k's own poses as indices of the global X (r x (d+1)n).
  bool Sample(const std::vector<std::vector<std::size_t>>& columns, int d, Matrix* X, std::uint64_t* updates,
              int* robots_done);

  static constexpr std::uint64_t kMixedAfter = 3;

 private:
  std::unique_ptr<mpi::SeqlockWindow> window_;
  bool enabled_ = false;
  std::uint64_t published_grid_ = 0;  // owner: the last instant published
  std::uint64_t sampled_grid_ = 0;    // rank 0: the last instant sampled
  Matrix state_;
  std::vector<unsigned char> out_;
  std::vector<std::vector<unsigned char>> latest_;
  std::vector<std::uint64_t> known_;
};

}  // namespace asapp

#endif  // ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_
