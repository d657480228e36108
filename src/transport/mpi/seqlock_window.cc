#include "asapp/transport/mpi/seqlock_window.h"

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

#include "asapp/transport/mpi/mpi_env.h"

namespace asapp::mpi {
namespace {

void StoreWord(unsigned char* at, std::uint64_t value) {
  __atomic_store_n(reinterpret_cast<std::uint64_t*>(at), value, __ATOMIC_RELEASE);
}

}  // namespace

std::size_t SeqlockWindow::SlotStride(std::size_t capacity) {
  return kSlotHeaderBytes + (capacity + 63) / 64 * 64;
}

SeqlockWindow::SeqlockWindow(MPI_Comm comm, std::size_t capacity_bytes) {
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
  CheckMpi(MPI_Win_allocate(static_cast<MPI_Aint>(bytes), 1, MPI_INFO_NULL, comm, &base, &win_), "MPI_Win_allocate");
  MPI_Win_set_errhandler(win_, MPI_ERRORS_RETURN);
  base_ = static_cast<unsigned char*>(base);
  std::memset(base_, 0, bytes);
  CheckMpi(MPI_Win_lock_all(MPI_MODE_NOCHECK, win_), "MPI_Win_lock_all");
  MPI_Win_sync(win_);
  // Nobody reads before every block is zeroed.
  CheckMpi(MPI_Barrier(comm), "MPI_Barrier (window creation)");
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
  std::uint64_t value = 0;
  CheckMpi(MPI_Get(&value, 8, MPI_BYTE, owner, static_cast<MPI_Aint>(offset), 8, MPI_BYTE, win_), "MPI_Get");
  CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
  return value;
}

bool SeqlockWindow::LatestSlot(int owner, std::size_t* slot, std::uint64_t* seq) {
  // Both slots' seq words in one round trip (two Gets, one flush).
  const std::size_t stride = SlotStride(capacity(owner));
  std::uint64_t seqs[2] = {0, 0};
  for (int k = 0; k < 2; ++k)
    CheckMpi(MPI_Get(&seqs[k], 8, MPI_BYTE, owner, static_cast<MPI_Aint>(k * stride), 8, MPI_BYTE, win_), "MPI_Get");
  CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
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
    CheckMpi(MPI_Get(buffer_.data(), static_cast<int>(8 + cap), MPI_BYTE, owner, static_cast<MPI_Aint>(slot + 8),
                     static_cast<int>(8 + cap), MPI_BYTE, win_),
             "MPI_Get");
    CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
    std::atomic_thread_fence(std::memory_order_seq_cst);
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
  CheckMpi(MPI_Get(out->data(), static_cast<int>(bytes), MPI_BYTE, owner, static_cast<MPI_Aint>(next + kSlotHeaderBytes),
                   static_cast<int>(bytes), MPI_BYTE, win_),
           "MPI_Get");
  CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
  return true;
}

}  // namespace asapp::mpi

