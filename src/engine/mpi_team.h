/// \file
/// MpiTeam: the collectives of the mpi executor (process_team.h) as MPI calls on one
/// communicator, one robot per rank. Start-up and end are collective (Allreduce of the step
/// inputs, Bcast of the lift, a barrier to a common clock zero, Gather of the records and
/// Gatherv of the lifted poses); during the loop no collective call is made. While tracing, each
/// rank refreshes its block of a snapshot window (mpi_snapshot.h) and a sampler thread on rank 0
/// evaluates the global metrics. Internal to the engine (not installed).
#ifndef ASAPP_ENGINE_MPI_TEAM_H_
#define ASAPP_ENGINE_MPI_TEAM_H_

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "asapp/engine/executors.h"
#include "asapp/transport/fault_injection.h"
#include "asapp/transport/id_translation.h"
#include "transport/mpi/mpi_transport.h"
#include "mpi_snapshot.h"
#include "process_team.h"

namespace asapp {

class MpiTraceSampler;

class MpiTeam : public TeamCollectives {
 public:
  /// `graph` is the whole graph (rank 0 always; may be null elsewhere), `own_graph` the one the
  /// rank's view was cut from, `problem` the whole graph's (rank 0, for the trace; else null).
  /// All outlive the team.
  MpiTeam(MPI_Comm comm, const PoseGraph* graph, const PoseGraph& own_graph, const LiftedProblem* problem,
          const SolveOptions& options,
          const mpi::MpiTransportOptions& transport_options, const ProgressCallback& progress,
          const std::atomic<bool>* interrupt);
  ~MpiTeam() override;

  TeamStepFacts ShareStepFacts(const RobotView& view, double* measured_rate_hz) override;
  bool ShareLift(int r, int d, Matrix* lift, std::string* error) override;
  bool AllOk(bool ok, std::string* error) override;
  Transport* BeginLoop(Agent& agent, std::string* error) override;
  void EachIteration(double now, Agent& agent, std::atomic<bool>* stop) override;
  void EndLoop(const AgentLoopResult& loop) override;
  double TeamTime(double local) const override { return local; }  // the barrier set a common zero
  std::optional<TeamFinal> Gather(const RobotFinal& mine) override;
  bool Interrupted() const override { return interrupt_ != nullptr && interrupt_->load(); }
  /// --verify: point-to-point separator blocks and reduce/broadcast sums (mpi_certificate_link.h).
  std::unique_ptr<CertificateLink> OpenCertificateLink(const Agent& agent) override;
  void RoundSample(const SolveProgress& sample) override;

  /// Rank 0: hand the newest complete snapshot to `checkpoint` every `period` seconds (before
  /// BeginLoop; see MpiExecutorOptions).
  using Checkpoint = std::function<void(const Matrix& X, double time_s, std::uint64_t updates)>;
  void SetCheckpoint(double period, Checkpoint checkpoint) {
    checkpoint_period_ = period;
    checkpoint_ = std::move(checkpoint);
  }

 private:
  /// Rank 0: which global columns each rank's poses are (from their vertex ids).
  bool LearnColumns(const Agent& agent, std::string* error);
  /// Rank 0: one summary line of the separator reads and the progress threads.
  /// Robot 0 receives every rank's list (others: *all untouched). Collective.
  void GatherWeights(const std::vector<EdgeWeight>& mine, std::vector<std::vector<EdgeWeight>>* all);
  void LogTransportStats(const std::vector<double>& extras) const;

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  const PoseGraph* graph_;
  const PoseGraph& own_graph_;
  const LiftedProblem* problem_;                   // rank 0
  const SolveOptions& options_;
  mpi::MpiTransportOptions transport_options_;
  double checkpoint_period_ = 0.0;
  Checkpoint checkpoint_;
  const ProgressCallback& progress_;
  const std::atomic<bool>* interrupt_;
  std::vector<std::vector<std::size_t>> columns_;  // rank 0
  std::unique_ptr<mpi::MpiTransport> transport_;
  std::unique_ptr<MpiSnapshot> snapshot_;
  std::optional<FaultInjectingTransport> lossy_;
  std::optional<IdTranslatingTransport> wire_;
  std::unique_ptr<MpiTraceSampler> sampler_;
  std::vector<TraceSample> samples_;  // every loop's, on one clock
  int rank_r_ = 0;                    // relaxation rank of the current loop (the agent's)
  double next_round_sample_ = 0.0, next_round_progress_ = 0.0;  // rank 0, transport clock
  std::optional<std::chrono::steady_clock::time_point> origin_;  // clock zero of the first loop
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_MPI_TEAM_H_
