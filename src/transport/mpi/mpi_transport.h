/// \file
/// MpiTransport: a robot's Transport when each robot is one MPI rank (rank == robot).
///
/// Pull, not push: each rank owns two SeqlockWindow blocks, its latest separators and its latest
/// status. PublishSeparators / PublishStatus only write the rank's own memory (a local copy that
/// costs the same for any number of neighbours and can never wait on a busy peer). Poll
/// reads each neighbour's separator block when the neighbour's version moved (one round trip when
/// it did not) and, every status_poll_period, every peer's status block; a read that keeps
/// overlapping writes gives up after max_read_attempts and the receiver keeps its stale copy,
/// which the asynchronous algorithm tolerates by design. A separator block ends with the sender's
/// edge weights (robust runs: a count, then i, j and the weight per edge). --latency holds each newly read message
/// for `latency` seconds before it is handed over. A stop request (Ctrl-C on any rank) travels in
/// the status block and is seen by every peer's next status poll.
///
/// Construction and destruction are collective over the communicator; nothing else is.
#ifndef ASAPP_TRANSPORT_MPI_MPI_TRANSPORT_H_
#define ASAPP_TRANSPORT_MPI_MPI_TRANSPORT_H_

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <memory>
#include <vector>

#include "transport/mpi/mpi_progress.h"
#include "transport/mpi/seqlock_window.h"
#include "asapp/transport/transport.h"

namespace asapp::mpi {

struct MpiTransportOptions {
  double latency = 0.0;             ///< Added in-flight latency of every message, seconds.
  int max_read_attempts = 8;        ///< Slot reads per poll before keeping the stale copy.
  double status_poll_period = 0.01;  ///< Seconds between reads of the peers' status blocks (statuses change every 0.02 s).
  /// Seconds between the progress thread's MPI calls; 0 = no thread. The thread lets a busy
  /// owner's window be read across hosts without waiting for its next MPI call (cost and
  /// latency: docs/DESIGN.md "MPI across hosts").
  double progress_period = 1e-3;
  /// Run the progress thread even when every window is shared memory (one node), where reads
  /// are plain loads and need no progress; off by default.
  bool progress_when_shared = false;
  /// The most edge weights one of its separator publications carries (--robust: its shared
  /// edges); sizes the window with the poses.
  std::size_t max_edge_weights = 0;
};

/// Encoded size of a separator message of `poses` poses at rank r, dimension d, with
/// `edge_weights` edge weights.
std::size_t SeparatorWireBytes(std::size_t poses, int r, int d, std::size_t edge_weights = 0);

class MpiTransport : public Transport {
 public:
  /// Collective over `comm`. `neighbours`: ranks whose separators this robot reads.
  /// `max_separator_poses`: the most poses one of its own publications holds. `origin`: the
  /// common zero of Now() (taken by the caller right after a barrier).
  MpiTransport(MPI_Comm comm, std::vector<int> neighbours, std::size_t max_separator_poses, int r, int d,
               const MpiTransportOptions& options, std::chrono::steady_clock::time_point origin);
  ~MpiTransport() override;

  void PublishSeparators(const SeparatorMessage& message) override;
  void PublishStatus(const StatusMessage& message) override;
  void Poll(MessageHandler& handler) override;
  double Now() const override;
  /// Moves the zero of Now() (call before the loop starts, right after a barrier).
  void SetClockOrigin(std::chrono::steady_clock::time_point origin) { origin_ = origin; }

  /// Asks every rank to stop (sets the flag in this rank's status block).
  void RequestStop();
  /// A peer asked to stop (seen by a status poll).
  bool peer_requested_stop() const { return peer_stop_.load(std::memory_order_relaxed); }

  const SeqlockReadStats& separator_read_stats() const { return separators_->stats(); }
  const SeqlockReadStats& status_read_stats() const { return status_->stats(); }
  const MpiProgressThread& progress() const { return *progress_; }
  int rank() const { return rank_; }

 private:
  struct Pending {
    double due = 0.0;
    bool is_status = false;
    SeparatorMessage separators;
    StatusMessage status;
  };
  void WriteStatus();
  void Deliver(MessageHandler& handler, double now);

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::vector<int> neighbours_;
  MpiTransportOptions options_;
  std::chrono::steady_clock::time_point origin_;
  std::unique_ptr<SeqlockWindow> separators_;
  std::unique_ptr<SeqlockWindow> status_;
  std::unique_ptr<MpiProgressThread> progress_;
  std::vector<std::uint64_t> known_separators_, known_status_;
  std::vector<unsigned char> buffer_;
  std::vector<double> encoded_;
  StatusMessage last_status_;
  bool stop_requested_ = false;
  std::atomic<bool> peer_stop_{false};
  double next_status_poll_ = 0.0;
  SeparatorMessage scratch_;
  std::deque<Pending> pending_;
};

}  // namespace asapp::mpi

#endif  // ASAPP_TRANSPORT_MPI_MPI_TRANSPORT_H_
