#include "transport/mpi/mpi_progress.h"

#include <time.h>

#include <chrono>

#include "transport/mpi/mpi_env.h"

namespace asapp::mpi {
namespace {

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double WallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

MpiProgressThread::MpiProgressThread(MPI_Comm comm, double period) {
  {
    MpiCallLock lock;
    CheckMpi(MPI_Comm_dup(comm, &comm_), "MPI_Comm_dup (progress thread)");
  }
  start_ = WallNow();
  if (period > 0.0) thread_ = std::thread([this, period] { Run(period); });
}

MpiProgressThread::~MpiProgressThread() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  MpiCallLock lock;
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

double MpiProgressThread::wall_seconds() const { return WallNow() - start_; }

void MpiProgressThread::Run(double period) {
  const double cpu0 = ThreadCpuSeconds();
  const auto step = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(period));
  auto next = std::chrono::steady_clock::now();
  while (!stop_.load(std::memory_order_relaxed)) {
    {
      MpiCallLock lock;
      int flag = 0;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm_, &flag, MPI_STATUS_IGNORE);
    }
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    cpu_seconds_.store(ThreadCpuSeconds() - cpu0, std::memory_order_relaxed);
    next += step;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace asapp::mpi
