// MpiSnapshot: the evaluation window of the mpi executor (INTERFACES.md "Privacy": global
// metrics are an evaluation feature). Each rank's block holds [updates, done, X_a]; the owner
// refreshes it every trace period once its robot is ready, and rank 0 reads every block to
// assemble one global X for trace.csv and progress lines. Uses the same seqlock window as the
// separators, so samples are consistent per robot (not across robots, as in-process).
#ifndef ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_
#define ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "asapp/agent/agent.h"
#include "asapp/transport/mpi/seqlock_window.h"

namespace asapp {

class MpiSnapshot {
 public:
  /// Collective. `enabled` false allocates empty blocks (no tracing).
  MpiSnapshot(MPI_Comm comm, const Agent& agent, int r, bool enabled);

  /// Owner: copies the agent's state into its block when `period` has passed since the last time.
  void MaybePublish(const Agent& agent, double now, double period);

  /// Rank 0: reads every block; false until every robot published once. `columns[k]` holds
  /// robot k's own poses as indices of the global X (r x (d+1)n).
  bool Sample(const std::vector<std::vector<std::size_t>>& columns, int d, Matrix* X, std::uint64_t* updates,
              int* robots_done);

 private:
  std::unique_ptr<mpi::SeqlockWindow> window_;
  bool enabled_ = false;
  double next_ = 0.0;
  Matrix state_;
  std::vector<unsigned char> out_;
  std::vector<std::vector<unsigned char>> latest_;
  std::vector<std::uint64_t> known_;
};

}  // namespace asapp

#endif  // ASAPP_SRC_ENGINE_MPI_SNAPSHOT_H_
