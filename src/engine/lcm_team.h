/// \file
/// LcmTeam: the collectives of the lcm executor (process_team.h) over LCM messages, with robot 0
/// as the meeting point and every wait bounded (a robot never blocks on a peer for longer than a
/// stated timeout):
///   step facts   computed locally (the whole graph gives the exact ones; a per-robot graph a
///                conservative bound: every robot a neighbour of all)
///   lift         robot 0 draws it and publishes it in its team record every team_period; the
///                others wait for it (hellos meanwhile), bounded by --time-limit
///   all ok       local (no robot can learn another's failure before the end)
///   loop         hellos, robot 0's team record (lift and anchor), --trace-snapshots
///   gather       robot 0 publishes its final anchor for final_linger seconds; with --gather the
///                others re-send their final poses and record until robot 0 acknowledges them
///                (bounded by gather_timeout); robot 0 keeps sets whose record decodes
/// The team clock is the system clock (exact on one host, NTP-close across hosts).
/// Internal to the engine (not installed).
#ifndef ASAPP_ENGINE_LCM_TEAM_H_
#define ASAPP_ENGINE_LCM_TEAM_H_

#include <atomic>
#include <memory>
#include <optional>
#include <vector>

#include "asapp/engine/lcm_executor.h"
#include "asapp/transport/fault_injection.h"
#include "asapp/transport/id_translation.h"
#include "asapp/transport/lcm_transport.h"
#include "lcm_snapshot_trace.h"
#include "process_team.h"

namespace asapp {

class LcmTeam : public TeamCollectives {
 public:
  /// `graph` is the graph this robot's view was cut from; `problem` (robot 0 with the whole
  /// graph, else null) evaluates trace snapshots; `facts` the step inputs this process knows.
  LcmTeam(std::unique_ptr<LcmTransport> lcm, const PoseGraph& graph, const TeamStepFacts& facts,
          const SolveOptions& options, const LcmRunOptions& lcm_options, const LiftedProblem* problem,
          const std::atomic<bool>* interrupt);
  ~LcmTeam() override;

  TeamStepFacts ShareStepFacts(const RobotView& view, double* measured_rate_hz) override;
  bool ShareLift(int r, int d, Matrix* lift, std::string* error) override;
  bool AllOk(bool ok, std::string* error) override;
  Transport* BeginLoop(Agent& agent, std::string* error) override;
  void EachIteration(double now, Agent& agent, std::atomic<bool>* stop) override;
  void EndLoop(const AgentLoopResult& loop) override;
  double TeamTime(double local) const override { return local + clock_offset_; }
  std::optional<TeamFinal> Gather(const RobotFinal& mine) override;
  bool Interrupted() const override { return interrupt_ != nullptr && interrupt_->load(); }
  /// --verify: its own LCM instance on `<team>/verify` (lcm_certificate_link.h).
  std::unique_ptr<CertificateLink> OpenCertificateLink(const Agent& agent) override;
  /// The rounds (--refine): a progress line of their team numbers (the same on every robot: each
  /// prints its own), at most once per progress period; robot 0 also keeps them, at most once
  /// per trace period, for the gathered trace (no poses travel for them).
  void RoundSample(const SolveProgress& sample) override;
  bool ClosesInLoop() const override { return true; }

  /// After Gather: robot 0's anchor [Y_a p_a] (empty if never heard), and whether it is final.
  const Matrix& anchor() const { return anchor_; }
  bool anchor_final() const { return anchor_final_; }
  /// Robot 0 with --gather: robots whose final poses did not arrive.
  const std::vector<int>& missing() const { return missing_; }
  const LcmTransport& transport() const { return *lcm_; }
  /// Robot 0 with the whole graph: who owns which pose, so that a final set naming another
  /// robot's poses is refused (docs/SECURITY.md). Must outlive the team.
  void SetPoseOwners(const Partition* owners) { owners_ = owners; }

 private:
  void MaybeHello(double now);
  void PrintProgress(double now, const Agent& agent);
  std::optional<TeamFinal> GatherAsRobotZero(const RobotFinal& mine);
  void WaitForRobotZero(const RobotFinal& mine);
  LcmPoseSet FinalSet(const RobotFinal& mine) const;

  std::unique_ptr<LcmTransport> lcm_;
  const PoseGraph& graph_;
  TeamStepFacts facts_;
  const SolveOptions& options_;
  const LcmRunOptions& lo_;
  const LiftedProblem* problem_;
  const Partition* owners_ = nullptr;
  const std::atomic<bool>* interrupt_;
  int robot_ = 0;
  std::optional<FaultInjectingTransport> delayed_;
  std::optional<IdTranslatingTransport> wire_;
  LcmHello hello_;
  double next_hello_ = 0.0, next_team_ = 0.0, next_progress_ = 0.0, next_round_progress_ = 0.0;
  LcmTeamRecord record_;       // robot 0's, published
  bool trace_snapshots_ = false;
  std::unique_ptr<LcmSnapshotTrace> trace_;
  std::vector<LcmPoseSet> early_finals_;  // robot 0: finals that arrived while it still traced
  std::vector<TraceSample> round_samples_;  // robot 0: the rounds' team numbers, system-clock times
  double next_round_sample_ = 0.0;
  double clock_offset_ = 0.0, t_loop_ = 0.0;
  std::vector<std::uint64_t> own_ids_;  // vertex ids of this robot's poses
  Matrix anchor_;
  bool anchor_final_ = false;
  std::vector<int> missing_;
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_LCM_TEAM_H_
