// A read must not wait for a busy owner (docs/DESIGN.md "MPI across hosts"): rank 1 publishes a block
// and then computes for 2 s without a single MPI call; rank 0 reads the block meanwhile. With osc
// sm on one host the Get never involves the owner; across hosts (osc pt2pt / ucx over TCP, see
// cross_host_test.sh) only the owner's progress thread can serve it. The read must complete in
// milliseconds. ASAPP_MPI_PROGRESS_PERIOD (seconds, default 1e-3, 0 = no thread) lets the
// cross-host script show the stall without the thread.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "transport/mpi/mpi_env.h"
#include "transport/mpi/mpi_progress.h"
#include "transport/mpi/seqlock_window.h"

namespace asapp::mpi {
namespace {

constexpr double kBusyS = 2.0;
constexpr double kReadBoundS = 0.5;  // a stalled read waits the rest of the 2 s (~1.7 s); served ones take ms (tens under heavy load)
constexpr std::size_t kBytes = 5 * 1024;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double ProgressPeriod() {
  const char* v = std::getenv("ASAPP_MPI_PROGRESS_PERIOD");
  return v != nullptr ? std::atof(v) : 1e-3;
}

TEST(BusyOwner, ReadCompletesWhileTheOwnerComputesWithoutMpiCalls) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size < 2) GTEST_SKIP() << "needs 2 ranks";
  SeqlockWindow window(MPI_COMM_WORLD, kBytes);
  MpiProgressThread progress(MPI_COMM_WORLD, ProgressPeriod());
  std::vector<unsigned char> block(kBytes, 7);
  if (rank == 1) window.Write(block.data(), block.size());
  MPI_Barrier(MPI_COMM_WORLD);
  // One read while the owner is idle in MPI: connections are set up lazily by some transports
  // (UCX), which is a start-up cost, not what this test is about.
  double warm_s = 0.0;
  if (rank == 0) {
    std::vector<unsigned char> out;
    std::uint64_t known = 0;
    const auto start = std::chrono::steady_clock::now();
    window.Read(1, &known, &out);
    warm_s = Seconds(start);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  double read_s = 0.0, first_read_s = 0.0, median_s = 0.0;
  bool fresh = false;
  if (rank == 1) {
    // Busy: pure computation, no MPI call, for kBusyS seconds.
    const auto start = std::chrono::steady_clock::now();
    volatile double x = 1.0;
    while (Seconds(start) < kBusyS) x = x * 1.0000001 + 1e-9;
  } else if (rank == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the owner is busy by now
    std::vector<unsigned char> out;
    std::uint64_t known = 0;
    auto start = std::chrono::steady_clock::now();
    fresh = window.Read(1, &known, &out) == SeqlockWindow::ReadStatus::kFresh && out == block;
    first_read_s = Seconds(start);
    // More reads of the busy owner (forcing full reads) for the median and the worst.
    std::vector<double> times{first_read_s};
    for (int k = 0; k < 20; ++k) {
      known = 0;
      start = std::chrono::steady_clock::now();
      window.Read(1, &known, &out);
      times.push_back(Seconds(start));
    }
    read_s = *std::max_element(times.begin(), times.end());
    std::nth_element(times.begin(), times.begin() + 10, times.end());
    median_s = times[10];
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) {
    std::printf("busy owner: warm-up read (owner idle in MPI) %.3f ms; owner busy: first read %.3f ms, worst of 21 "
                "reads %.3f ms, median %.3f ms (progress period %g s, %s)\n",
                1e3 * warm_s, 1e3 * first_read_s, 1e3 * read_s, 1e3 * median_s, ProgressPeriod(), ThreadLevelName(ProvidedThreadLevel()).c_str());
    ::testing::Test::RecordProperty("worst_read_ms", std::to_string(1e3 * read_s));
    EXPECT_TRUE(fresh) << "the read did not return the owner's block";
    EXPECT_LT(read_s, kReadBoundS) << "a read waited for the busy owner";
  }
  if (rank == 1) {
    std::printf("busy owner: progress thread used %.2f%% of a core (%llu wake-ups)\n",
                100.0 * progress.cpu_seconds() / std::max(1e-9, progress.wall_seconds()),
                static_cast<unsigned long long>(progress.wakeups()));
  }
}

}  // namespace
}  // namespace asapp::mpi
