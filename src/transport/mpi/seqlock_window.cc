#include "transport/mpi/seqlock_window.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "transport/mpi/mpi_env.h"

namespace asapp::mpi {
namespace {

void StoreWord(unsigned char* at, std::uint64_t value) {
  __atomic_store_n(reinterpret_cast<std::uint64_t*>(at), value, __ATOMIC_RELEASE);
}

}  // namespace

std::size_t SeqlockWindow::SlotStride(std::size_t capacity) {
  return kSlotHeaderBytes + (capacity + 63) / 64 * 64;
}

bool SeqlockWindow::SharedMemoryWanted() {
  const char* v = std::getenv("ASAPP_MPI_SHARED_WINDOWS");
  return v == nullptr || std::string(v) != "0";
}

SeqlockWindow::SeqlockWindow(MPI_Comm comm, std::size_t capacity_bytes, WindowKind kind) {
  MpiCallLock lock;
  MPI_Comm_rank(comm, &rank_);
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<unsigned long long> caps(static_cast<std::size_t>(size));
  unsigned long long mine = capacity_bytes;
  CheckMpi(MPI_Allgather(&mine, 1, MPI_UNSIGNED_LONG_LONG, caps.data(), 1, MPI_UNSIGNED_LONG_LONG, comm),
           "MPI_Allgather (window capacities)");
  for (unsigned long long c : caps) capacities_.push_back(static_cast<std::size_t>(c));
  const std::size_t bytes = 2 * SlotStride(capacity_bytes);
  void* base = nullptr;
  // Every rank on one node: a shared-memory window, read by plain loads (no owner progress, no
  // one-sided component needed). Otherwise one-sided Gets.
  int all_local = 0;
  if (kind == WindowKind::kAuto && SharedMemoryWanted()) {
    MPI_Comm node = MPI_COMM_NULL;
    CheckMpi(MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
    int node_size = 0;
    MPI_Comm_size(node, &node_size);
    MPI_Comm_free(&node);
    const int local = node_size == size ? 1 : 0;
    CheckMpi(MPI_Allreduce(&local, &all_local, 1, MPI_INT, MPI_MIN, comm), "MPI_Allreduce (window kind)");
  }
  if (all_local == 1) {
    // A one-sided component chosen by the user may not offer shared windows (Open MPI with
    // --mca osc ucx or pt2pt): then fall back to MPI_Win_allocate.
    MPI_Comm quiet = MPI_COMM_NULL;
    CheckMpi(MPI_Comm_dup(comm, &quiet), "MPI_Comm_dup (window)");
    MPI_Comm_set_errhandler(quiet, MPI_ERRORS_RETURN);
    const int rc = MPI_Win_allocate_shared(static_cast<MPI_Aint>(bytes), 1, MPI_INFO_NULL, quiet, &base, &win_);
    MPI_Comm_free(&quiet);
    int ok = rc == MPI_SUCCESS ? 1 : 0, all_ok = 0;
    CheckMpi(MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, comm), "MPI_Allreduce (shared window)");
    if (all_ok == 0 && ok == 1) MPI_Win_free(&win_);
    all_local = all_ok;
  }
  if (all_local == 1) {
    for (int k = 0; k < size; ++k) {
      MPI_Aint peer_bytes = 0;
      int disp = 0;
      void* ptr = nullptr;
      CheckMpi(MPI_Win_shared_query(win_, k, &peer_bytes, &disp, &ptr), "MPI_Win_shared_query");
      peers_.push_back(static_cast<unsigned char*>(ptr));
    }
  } else {
    CheckMpi(MPI_Win_allocate(static_cast<MPI_Aint>(bytes), 1, MPI_INFO_NULL, comm, &base, &win_), "MPI_Win_allocate");
  }
  MPI_Win_set_errhandler(win_, MPI_ERRORS_RETURN);
  base_ = static_cast<unsigned char*>(base);
  std::memset(base_, 0, bytes);
  CheckMpi(MPI_Win_lock_all(MPI_MODE_NOCHECK, win_), "MPI_Win_lock_all");
  MPI_Win_sync(win_);
  // Nobody reads before every block is zeroed.
  CheckMpi(MPI_Barrier(comm), "MPI_Barrier (window creation)");
}

void SeqlockWindow::Fetch(int owner, std::size_t offset, void* to, std::size_t bytes) {
  if (shared()) {
    std::memcpy(to, peers_[static_cast<std::size_t>(owner)] + offset, bytes);
    return;
  }
  CheckMpi(MPI_Get(to, static_cast<int>(bytes), MPI_BYTE, owner, static_cast<MPI_Aint>(offset), static_cast<int>(bytes),
                   MPI_BYTE, win_),
           "MPI_Get");
}

void SeqlockWindow::Complete(int owner) {
  if (shared()) {
    std::atomic_thread_fence(std::memory_order_seq_cst);
    return;
  }
  CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
  std::atomic_thread_fence(std::memory_order_seq_cst);
}

SeqlockWindow::~SeqlockWindow() {
  if (win_ == MPI_WIN_NULL) return;
  MpiCallLock lock;
  MPI_Win_unlock_all(win_);
  MPI_Win_free(&win_);
}

void SeqlockWindow::Write(const void* data, std::size_t bytes) {
  if (bytes > capacity(rank_))
    throw std::length_error("SeqlockWindow::Write: " + std::to_string(bytes) + " bytes exceed the capacity " +
                            std::to_string(capacity(rank_)));
  const std::uint64_t w = version_ + 1;
  unsigned char* slot = base_ + (w % 2) * SlotStride(capacity(rank_));
  MpiCallLock lock;
  StoreWord(slot, 2 * w - 1);
  std::atomic_thread_fence(std::memory_order_seq_cst);
  MPI_Win_sync(win_);
  std::memcpy(slot + kSlotHeaderBytes, data, bytes);
  StoreWord(slot + 8, bytes);
  std::atomic_thread_fence(std::memory_order_seq_cst);
  MPI_Win_sync(win_);
  StoreWord(slot, 2 * w);
  std::atomic_thread_fence(std::memory_order_seq_cst);
  MPI_Win_sync(win_);
  version_ = w;
}

std::uint64_t SeqlockWindow::GetWord(int owner, std::size_t offset) {
  if (shared()) {
    std::atomic_thread_fence(std::memory_order_seq_cst);
    return __atomic_load_n(reinterpret_cast<const std::uint64_t*>(peers_[static_cast<std::size_t>(owner)] + offset),
                           __ATOMIC_ACQUIRE);
  }
  std::uint64_t value = 0;
  Fetch(owner, offset, &value, 8);
  Complete(owner);
  return value;
}

bool SeqlockWindow::LatestSlot(int owner, std::size_t* slot, std::uint64_t* seq) {
  // Both slots' seq words in one round trip (two Gets, one flush).
  const std::size_t stride = SlotStride(capacity(owner));
  std::uint64_t seqs[2] = {0, 0};
  if (shared()) {
    for (int k = 0; k < 2; ++k) seqs[k] = GetWord(owner, static_cast<std::size_t>(k) * stride);
  } else {
    for (int k = 0; k < 2; ++k) Fetch(owner, static_cast<std::size_t>(k) * stride, &seqs[k], 8);
    Complete(owner);
  }
  // The newest completed write: the larger even seq (an odd one is being written).
  int best = -1;
  for (int k = 0; k < 2; ++k)
    if (seqs[k] % 2 == 0 && seqs[k] > 0 && (best < 0 || seqs[k] > seqs[best])) best = k;
  if (best < 0) return false;
  *slot = static_cast<std::size_t>(best) * stride;
  *seq = seqs[best];
  return true;
}

std::uint64_t SeqlockWindow::RemoteVersion(int owner) {
  MpiCallLock lock;
  std::size_t slot = 0;
  std::uint64_t seq = 0;
  return LatestSlot(owner, &slot, &seq) ? seq / 2 : 0;
}

SeqlockWindow::ReadStatus SeqlockWindow::Read(int owner, std::uint64_t* known_version, std::vector<unsigned char>* out,
                                              int max_attempts) {
  ++stats_.polls;
  const std::size_t cap = capacity(owner);
  MpiCallLock lock;
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    std::size_t slot = 0;
    std::uint64_t seq = 0;
    if (!LatestSlot(owner, &slot, &seq)) {
      if (attempt == 0 && GetWord(owner, 0) == 0 && GetWord(owner, SlotStride(cap)) == 0) return ReadStatus::kEmpty;
      ++stats_.overlapped;  // the only written slot is being rewritten
      continue;
    }
    if (seq / 2 <= *known_version) return ReadStatus::kUnchanged;
    ++stats_.attempts;
    // Size word and the whole payload capacity in one Get, then the seq again.
    buffer_.resize(8 + cap);
    Fetch(owner, slot + 8, buffer_.data(), 8 + cap);
    Complete(owner);
    if (GetWord(owner, slot) != seq) {
      ++stats_.overlapped;
      continue;
    }
    std::uint64_t bytes = 0;
    std::memcpy(&bytes, buffer_.data(), 8);
    if (bytes > cap) {
      ++stats_.overlapped;
      continue;
    }
    out->assign(buffer_.begin() + 8, buffer_.begin() + 8 + static_cast<std::ptrdiff_t>(bytes));
    *known_version = seq / 2;
    ++stats_.fresh;
    return ReadStatus::kFresh;
  }
  ++stats_.stale;
  return ReadStatus::kStale;
}

bool SeqlockWindow::UnprotectedRead(int owner, std::vector<unsigned char>* out) {
  MpiCallLock lock;
  std::size_t slot = 0;
  std::uint64_t seq = 0;
  if (!LatestSlot(owner, &slot, &seq)) return false;
  const std::size_t next = slot == 0 ? SlotStride(capacity(owner)) : 0;  // the slot written next
  const std::uint64_t bytes = capacity(owner);
  out->resize(bytes);
  Fetch(owner, next + kSlotHeaderBytes, out->data(), bytes);
  Complete(owner);
  return true;
}

}  // namespace asapp::mpi

