// SeqlockWindow under a writer that never pauses (two ranks): rank 1 rewrites its block as fast
// as it can while rank 0 reads it >= 1e5 times. Every block carries its write number in every
// word, so a torn copy is detected word by word. The test also counts reads that overlapped a
// write (the writer finished a write while the read was under way, or the slot's seq moved):
// zero would mean the race was never exercised. One plain MPI_Get of the slot being rewritten,
// without the protocol, is measured for comparison (docs/DESIGN.md "Torn reads and the seqlock": ~80% torn).
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "transport/mpi/mpi_env.h"
#include "transport/mpi/seqlock_window.h"

namespace asapp::mpi {
namespace {

constexpr std::size_t kWords = 640;          // 5 KB, a CSAIL-sized separator block
constexpr std::uint64_t kReads = 100000;
constexpr double kWriterDeadlineS = 60.0;    // bounded even if the reader dies

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

bool Consistent(const std::vector<unsigned char>& bytes, std::uint64_t* write) {
  if (bytes.size() != kWords * 8) return false;
  const auto* w = reinterpret_cast<const std::uint64_t*>(bytes.data());
  *write = w[0];
  for (std::size_t i = 1; i < kWords; ++i)
    if (w[i] != w[0] * 1000003ULL + i) return false;
  return true;
}

/// The torn-read experiment on a window of `kind`; `min_good` consistent reads are required.
void TornReadExperiment(WindowKind kind, std::uint64_t min_good, double deadline_s) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size < 2) GTEST_SKIP() << "needs 2 ranks";
  SeqlockWindow data(MPI_COMM_WORLD, kWords * 8, kind);
  SeqlockWindow control(MPI_COMM_WORLD, 8);  // rank 0 signals "done" by writing its block
  std::uint64_t torn = 0, overlapped_reads = 0, good = 0, raw_torn = 0, raw_reads = 0, writes = 0;
  const auto start = std::chrono::steady_clock::now();
  if (rank == 1) {
    std::vector<std::uint64_t> block(kWords);
    for (std::uint64_t w = 1;; ++w) {
      block[0] = w;
      for (std::size_t i = 1; i < kWords; ++i) block[i] = w * 1000003ULL + i;
      data.Write(block.data(), kWords * 8);
      ++writes;
      if (w % 64 == 0 && (control.RemoteVersion(0) > 0 || Seconds(start) > kWriterDeadlineS + deadline_s)) break;
    }
  } else if (rank == 0) {
    std::vector<unsigned char> out;
    while (data.RemoteVersion(1) == 0) std::this_thread::yield();
    while (good < kReads && Seconds(start) < deadline_s) {
      std::uint64_t known = 0;  // always read the slot, never "unchanged"
      const std::uint64_t before = data.RemoteVersion(1);
      const auto status = data.Read(1, &known, &out);
      const std::uint64_t after = data.RemoteVersion(1);
      if (after != before) ++overlapped_reads;
      if (status != SeqlockWindow::ReadStatus::kFresh) continue;
      std::uint64_t write = 0;
      if (!Consistent(out, &write) || write != known) {
        ++torn;
      } else {
        ++good;
      }
    }
    // Without the protocol: one Get of the slot the writer fills next (a single-buffered block).
    std::vector<unsigned char> image;
    const auto raw_start = std::chrono::steady_clock::now();
    for (; raw_reads < 20000 && Seconds(raw_start) < 10.0; ++raw_reads) {
      std::uint64_t write = 0;
      if (data.UnprotectedRead(1, &image) && !Consistent(image, &write)) ++raw_torn;
    }
    const std::uint64_t one = 1;
    control.Write(&one, 8);
  }
  // Share the counts (collective, outside any assertion).
  unsigned long long local[7] = {torn, overlapped_reads, good, raw_torn, raw_reads, writes,
                                 data.stats().overlapped};
  unsigned long long sum[7] = {};
  MPI_Allreduce(local, sum, 7, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (rank == 0) {
    std::printf("seqlock (%s window): %llu consistent reads, %llu torn, %llu overlapped a completed write, %llu slot reads "
                "retried (seq changed), writer %llu writes, %llu stale; raw Get: %llu of %llu torn (%.1f%%)\n",
                data.shared() ? "shared-memory" : "RMA", sum[2], sum[0], sum[1], sum[6], sum[5], static_cast<unsigned long long>(data.stats().stale), sum[3],
                sum[4], sum[4] > 0 ? 100.0 * static_cast<double>(sum[3]) / static_cast<double>(sum[4]) : 0.0);
    ::testing::Test::RecordProperty("overlapped_reads", std::to_string(sum[1]));
    ::testing::Test::RecordProperty("raw_torn", std::to_string(sum[3]));
    EXPECT_EQ(sum[0], 0u) << "torn reads";
    EXPECT_GE(sum[2], min_good) << "too few consistent reads before the deadline";
    EXPECT_GT(sum[1] + sum[6], 0u) << "no read overlapped a write: the race was not exercised";
  }
}

TEST(SeqlockWindow, NoTornReadsUnderAContinuousWriter) {
  // The window production uses (shared memory on one host): 1e5 consistent reads.
  TornReadExperiment(WindowKind::kAuto, kReads, kWriterDeadlineS);
}

TEST(SeqlockWindow, NoTornReadsThroughRmaGets) {
  // MPI_Get path (across hosts). Where Gets need the owner's progress, a writer that never
  // pauses keeps most reads overlapping, so only some consistent reads are required here.
  char version[MPI_MAX_LIBRARY_VERSION_STRING] = {};
  int length = 0;
  MPI_Get_library_version(version, &length);
  if (std::string(version).find("MPICH") != std::string::npos)
    GTEST_SKIP() << "open issue: with MPICH 4.0 on one host, Gets of a window whose owner rewrites it without "
                    "pause never saw a complete write in 20 s (one-host runs use shared-memory windows instead)";
  TornReadExperiment(WindowKind::kRma, 1, 20.0);
}

}  // namespace
}  // namespace asapp::mpi
