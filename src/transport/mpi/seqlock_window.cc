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
  const std::size_t bytes = kHeaderBytes + 2 * SlotStride(capacity_bytes);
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
  unsigned char* slot = base_ + kHeaderBytes + (w % 2) * SlotStride(capacity(rank_));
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
  StoreWord(base_, w);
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

std::uint64_t SeqlockWindow::RemoteVersion(int owner) {
  MpiCallLock lock;
  return GetWord(owner, 0);
}

SeqlockWindow::ReadStatus SeqlockWindow::Read(int owner, std::uint64_t* known_version, std::vector<unsigned char>* out,
                                              int max_attempts) {
  ++stats_.polls;
  const std::size_t stride = SlotStride(capacity(owner));
  const std::size_t cap = capacity(owner);
  MpiCallLock lock;
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    const std::uint64_t w = GetWord(owner, 0);
    if (w == 0) return ReadStatus::kEmpty;
    if (w <= *known_version) return ReadStatus::kUnchanged;
    const std::size_t slot = kHeaderBytes + (w % 2) * stride;
    ++stats_.attempts;
    // seq first, alone: the size word and the payload are then covered by the seq re-check.
    const std::uint64_t seq = GetWord(owner, slot);
    if (seq % 2 == 1 || seq < 2 * w) {
      ++stats_.overlapped;
      continue;
    }
    std::atomic_thread_fence(std::memory_order_seq_cst);
    const std::uint64_t bytes = GetWord(owner, slot + 8);
    if (bytes > cap) {
      ++stats_.overlapped;
      continue;
    }
    out->resize(bytes);
    if (bytes > 0) {
      CheckMpi(MPI_Get(out->data(), static_cast<int>(bytes), MPI_BYTE, owner, static_cast<MPI_Aint>(slot + kSlotHeaderBytes),
                       static_cast<int>(bytes), MPI_BYTE, win_),
               "MPI_Get");
      CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
    }
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (GetWord(owner, slot) != seq) {
      ++stats_.overlapped;
      continue;
    }
    *known_version = seq / 2;
    ++stats_.fresh;
    return ReadStatus::kFresh;
  }
  ++stats_.stale;
  return ReadStatus::kStale;
}

}  // namespace asapp::mpi

namespace asapp::mpi {

bool SeqlockWindow::UnprotectedRead(int owner, std::vector<unsigned char>* out) {
  MpiCallLock lock;
  const std::uint64_t w = GetWord(owner, 0);
  if (w == 0) return false;
  const std::size_t slot = kHeaderBytes + ((w + 1) % 2) * SlotStride(capacity(owner));
  const std::uint64_t bytes = GetWord(owner, slot + 8);
  if (bytes == 0 || bytes > capacity(owner)) return false;
  out->resize(bytes);
  CheckMpi(MPI_Get(out->data(), static_cast<int>(bytes), MPI_BYTE, owner, static_cast<MPI_Aint>(slot + kSlotHeaderBytes),
                   static_cast<int>(bytes), MPI_BYTE, win_),
           "MPI_Get");
  CheckMpi(MPI_Win_flush(owner, win_), "MPI_Win_flush");
  return true;
}

}  // namespace asapp::mpi
