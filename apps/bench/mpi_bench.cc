// asapp_mpi_bench: cost of one separator publication and one read through the MPI transport's
// seqlock windows, at the separator sizes of real graphs split among the ranks.
//
//   mpirun -np 5 --mca osc sm asapp_mpi_bench --datasets DIR [--graphs CSAIL.g2o,sphere2500.g2o]
//          [--reps 2000] [--rank 5]
//
// For each graph, rank K takes robot K's contiguous block, sizes its window for its separators at
// relaxation rank r, and then: (quiet) every rank reads every neighbour's block `reps` times while
// nobody writes; (live) every rank alternates one publication and one read of each neighbour, so
// reads race with writes. Rank 0 prints median and p99 over all ranks (microseconds).
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "transport/mpi/mpi_env.h"
#include "transport/mpi/mpi_transport.h"
#include "transport/mpi/seqlock_window.h"

namespace {

using asapp::mpi::SeqlockWindow;
using Clock = std::chrono::steady_clock;

double Us(Clock::time_point since) { return std::chrono::duration<double, std::micro>(Clock::now() - since).count(); }

/// Median and p99 of every rank's samples, on rank 0.
void Report(const char* what, std::vector<double> samples, int rank, int size) {
  int n = static_cast<int>(samples.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  int total = 0;
  for (int k = 0; k < size; ++k) {
    offsets[static_cast<std::size_t>(k)] = total;
    total += counts[static_cast<std::size_t>(k)];
  }
  std::vector<double> all(static_cast<std::size_t>(std::max(total, 1)));
  MPI_Gatherv(samples.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank != 0 || total == 0) return;
  all.resize(static_cast<std::size_t>(total));
  std::sort(all.begin(), all.end());
  const auto at = [&](double q) { return all[std::min(all.size() - 1, static_cast<std::size_t>(q * static_cast<double>(all.size())))]; };
  std::printf("  %-34s median %8.2f us   p99 %8.2f us   (%d samples)\n", what, at(0.5), at(0.99), total);
}

int Run(int argc, char** argv) {
  std::string datasets = std::getenv("ASAPP_DATASETS") ? std::getenv("ASAPP_DATASETS") : "";
  std::string graphs = "CSAIL.g2o,sphere2500.g2o";
  int reps = 2000, r = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--datasets" && has) datasets = argv[++i];
    else if (a == "--graphs" && has) graphs = argv[++i];
    else if (a == "--reps" && has) reps = std::atoi(argv[++i]);
    else if (a == "--rank" && has) r = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: mpirun -np N asapp_mpi_bench --datasets DIR [--graphs A.g2o,B.g2o] [--reps 2000] [--rank 5]\n");
      return 2;
    }
  }
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::stringstream list(graphs);
  for (std::string name; std::getline(list, name, ',');) {
    const asapp::PoseGraph graph = asapp::ReadG2o(datasets + "/" + name);
    const asapp::Partition partition = asapp::PartitionGraph(graph, size);
    const asapp::RobotView view = asapp::MakeRobotView(graph, partition, rank);
    const std::size_t bytes = asapp::mpi::SeparatorWireBytes(view.separators.size(), r, graph.dim());
    unsigned long long mine = bytes, largest = 0;
    MPI_Reduce(&mine, &largest, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, 0, MPI_COMM_WORLD);
    if (rank == 0)
      std::printf("%s: %zu poses, %d ranks, rank %d: robot 0 publishes %zu separators (%zu bytes), largest %llu bytes, %s\n",
                  name.c_str(), graph.num_poses(), size, r, view.separators.size(), bytes, largest,
                  asapp::mpi::ThreadLevelName(asapp::mpi::ProvidedThreadLevel()).c_str());
    SeqlockWindow window(MPI_COMM_WORLD, bytes);
    std::vector<unsigned char> block(bytes, 1), out;
    std::vector<double> publish, quiet, live;
    for (int k = 0; k < reps; ++k) {
      const auto t = Clock::now();
      window.Write(block.data(), block.size());
      publish.push_back(Us(t));
    }
    MPI_Barrier(MPI_COMM_WORLD);
    for (int k = 0; k < reps; ++k) {
      for (int from : view.neighbours) {
        std::uint64_t known = 0;
        const auto t = Clock::now();
        window.Read(from, &known, &out);
        quiet.push_back(Us(t));
      }
    }
    MPI_Barrier(MPI_COMM_WORLD);
    const std::uint64_t attempts0 = window.stats().attempts, fresh0 = window.stats().fresh;
    for (int k = 0; k < reps; ++k) {
      window.Write(block.data(), block.size());
      for (int from : view.neighbours) {
        std::uint64_t known = 0;
        const auto t = Clock::now();
        window.Read(from, &known, &out);
        live.push_back(Us(t));
      }
    }
    double ratio[2] = {static_cast<double>(window.stats().attempts - attempts0),
                       static_cast<double>(window.stats().fresh - fresh0)};
    double sum[2] = {0, 0};
    MPI_Reduce(ratio, sum, 2, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    Report("publish (own window)", publish, rank, size);
    Report("read, owners quiet", quiet, rank, size);
    Report("read, owners publishing", live, rank, size);
    if (rank == 0 && sum[1] > 0) std::printf("  slot reads per fresh copy while publishing: %.3f\n", sum[0] / sum[1]);
    MPI_Barrier(MPI_COMM_WORLD);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  if (!asapp::mpi::InitMpi(&argc, &argv, &error)) {
    std::fprintf(stderr, "asapp_mpi_bench: %s\n", error.c_str());
    return 1;
  }
  int code = 1;
  try {
    code = Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asapp_mpi_bench: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  asapp::mpi::FinalizeMpi();
  return code;
}
