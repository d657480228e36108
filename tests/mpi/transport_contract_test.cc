// The transport contract (tests/transport/transport_contract.h) on MpiTransport: mpiexec starts
// three ranks, each the endpoint of its own robot (rank == robot) on the line 0 - 1 - 2. All
// ranks play their parts of a phase at once and meet in MPI_Barrier after it, so receivers poll
// while senders write, as in a real run.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "transport/mpi/mpi_env.h"
#include "transport/mpi/mpi_transport.h"
#include "transport/transport_contract.h"

namespace asapp::contract {
namespace {

/// One zero of Now() for every rank: rank 0's steady clock right after a barrier. The steady
/// clock is one clock for all processes of a host, and the test runs on one host, so the
/// ranks' clocks agree and a send time can be compared with the receiver's Now().
std::chrono::steady_clock::time_point CommonOrigin() {
  MPI_Barrier(MPI_COMM_WORLD);
  long long ticks = std::chrono::steady_clock::now().time_since_epoch().count();
  MPI_Bcast(&ticks, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(ticks));
}

class RankTeam : public Team {
 public:
  explicit RankTeam(const TeamOptions& o) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    mpi::MpiTransportOptions options;
    options.latency = o.latency;
    options.max_edge_weights = kMaxEdgeWeights;
    transport_ = std::make_unique<mpi::MpiTransport>(MPI_COMM_WORLD, Line()[static_cast<std::size_t>(rank_)], kMaxPoses,
                                                     kR, kD, options, CommonOrigin());
  }

  void Phase(const std::vector<Part>& parts) override {
    for (const Part& part : parts)
      for (int robot : part.robots)
        if (robot == rank_) part.play(robot, *transport_);
    MPI_Barrier(MPI_COMM_WORLD);
  }

 private:
  int rank_ = 0;
  std::unique_ptr<mpi::MpiTransport> transport_;  // destroyed collectively with the team
};

Backend MpiBackend() {
  Backend b;
  b.name = "mpi";  // newest-wins windows; statuses read every status_poll_period
  b.promises.sequence_intact = true;
  b.promises.stamps_intact = true;
  b.promises.latency = true;
  b.make = [](const TeamOptions& o) -> std::unique_ptr<Team> { return std::make_unique<RankTeam>(o); };
  b.unavailable = [] {
    int size = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    return size == kRobots ? std::string()
                           : "needs " + std::to_string(kRobots) + " ranks (mpiexec -n " + std::to_string(kRobots) +
                                 "), found " + std::to_string(size);
  };
  return b;
}

INSTANTIATE_TEST_SUITE_P(Backends, TransportContract, ::testing::Values(MpiBackend()), BackendName);

}  // namespace
}  // namespace asapp::contract
