/// \file
/// SeqlockWindow: one block per rank in an MPI RMA window, written only by its owner (plain stores
/// into its own memory) and read by any rank with MPI_Get inside one passive-target epoch
/// (MPI_Win_lock_all with MPI_MODE_NOCHECK, opened at construction, closed at destruction).
///
/// A Get of memory its owner is rewriting can return torn bytes (docs/DESIGN.md "Torn reads and
/// the seqlock"), so each block is a double-buffered seqlock:
///
///   slot 0  [seq (u64) | size (u64) | payload capacity]   written by even-numbered writes
///   slot 1  [seq (u64) | size (u64) | payload capacity]   written by odd-numbered writes
///
/// Write number w goes to slot w % 2: seq = 2w - 1 (odd: being written), copy payload and size,
/// seq = 2w, with a fence and MPI_Win_sync between the steps. A reader needs three round trips:
/// both slots' seqs (two Gets, one flush; the larger even one is the newest complete write), the
/// size word and payload of that slot (one Get), and its seq again; an unchanged even seq means a
/// consistent copy of write seq / 2. A poll that finds no newer version costs the first round trip
/// only. Alternating slots keep the reader off the slot being written unless the writer laps it;
/// then it retries a bounded number of times and otherwise reports kStale so the caller keeps its
/// previous copy. The owner never waits for a reader and vice versa.
///
/// When every rank runs on one node (MPI_COMM_TYPE_SHARED), the window is an MPI-3 shared-memory
/// window (MPI_Win_allocate_shared) and reads are plain loads from the owner's memory, whatever the
/// MPI library and its one-sided components (MPICH's RMA would otherwise wait for the owner's
/// progress even on one host). ASAPP_MPI_SHARED_WINDOWS=0 or WindowKind::kRma forces MPI_Get.
#ifndef ASAPP_TRANSPORT_MPI_SEQLOCK_WINDOW_H_
#define ASAPP_TRANSPORT_MPI_SEQLOCK_WINDOW_H_

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace asapp::mpi {

/// What reads cost and found (per window, this rank as reader).
struct SeqlockReadStats {
  std::uint64_t polls = 0;       ///< Read calls.
  std::uint64_t fresh = 0;       ///< Calls that returned a new consistent copy.
  std::uint64_t attempts = 0;    ///< Slot reads (>= fresh; more when a write overlapped).
  std::uint64_t overlapped = 0;  ///< Slot reads rejected because their seq changed or was odd.
  std::uint64_t stale = 0;       ///< Calls that gave up after the retry bound (caller kept its copy).
};

/// How readers reach a block: kAuto = shared memory when all ranks share a node, else RMA.
enum class WindowKind { kAuto, kRma };

class SeqlockWindow {
 public:
  enum class ReadStatus { kEmpty, kUnchanged, kFresh, kStale };

  /// Collective over `comm`: every rank allocates its block for payloads up to
  /// `capacity_bytes` (ranks may differ) and learns everyone's capacity.
  SeqlockWindow(MPI_Comm comm, std::size_t capacity_bytes, WindowKind kind = WindowKind::kAuto);
  /// Collective: closes the epoch and frees the window.
  ~SeqlockWindow();
  SeqlockWindow(const SeqlockWindow&) = delete;
  SeqlockWindow& operator=(const SeqlockWindow&) = delete;

  /// Owner: publishes `bytes` bytes (<= own capacity) as the next version. Never blocks on readers.
  void Write(const void* data, std::size_t bytes);
  /// Owner: number of completed writes.
  std::uint64_t version() const { return version_; }

  /// Reads `owner`'s block when its version is newer than `*known_version`: on kFresh `out` holds
  /// the payload and `*known_version` its version; otherwise both are left alone. At most
  /// `max_attempts` slot reads.
  ReadStatus Read(int owner, std::uint64_t* known_version, std::vector<unsigned char>* out, int max_attempts = 8);
  /// `owner`'s completed writes as seen now (one round trip).
  std::uint64_t RemoteVersion(int owner);

  /// Tests and benchmarks only: one plain Get of the payload of the slot `owner` writes next,
  /// without the seqlock checks (what a single-buffered block would give). False when empty.
  bool UnprotectedRead(int owner, std::vector<unsigned char>* out);

  std::size_t capacity(int owner) const { return capacities_.at(static_cast<std::size_t>(owner)); }
  int rank() const { return rank_; }
  /// Reads are loads from a shared-memory window (see file comment).
  bool shared() const { return !peers_.empty(); }
  int size() const { return static_cast<int>(capacities_.size()); }
  const SeqlockReadStats& stats() const { return stats_; }

 private:
  static constexpr std::size_t kSlotHeaderBytes = 16;
  static std::size_t SlotStride(std::size_t capacity);
  static bool SharedMemoryWanted();
  std::uint64_t GetWord(int owner, std::size_t offset);
  /// Starts copying `bytes` at `offset` of `owner`'s block (Get, or memcpy when shared).
  void Fetch(int owner, std::size_t offset, void* to, std::size_t bytes);
  /// Completes the fetches from `owner` (flush, or a fence when shared).
  void Complete(int owner);
  /// Offset and seq of `owner`'s newest complete slot; false when none is complete.
  bool LatestSlot(int owner, std::size_t* slot, std::uint64_t* seq);

  MPI_Win win_ = MPI_WIN_NULL;
  unsigned char* base_ = nullptr;  // own block
  std::vector<unsigned char*> peers_;  // every rank's block when shared (else empty)
  int rank_ = 0;
  std::vector<std::size_t> capacities_;
  std::uint64_t version_ = 0;
  SeqlockReadStats stats_;
  std::vector<unsigned char> buffer_;  // size word + payload of the slot being read
};

}  // namespace asapp::mpi

#endif  // ASAPP_TRANSPORT_MPI_SEQLOCK_WINDOW_H_
