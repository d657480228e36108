// The mpi executor's collectives (see mpi_team.h).
#include "mpi_team.h"

#include "engine/mpi_certificate_link.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>

#include "asapp/common/logging.h"
#include "transport/mpi/mpi_env.h"
#include "robot_report_codec.h"

namespace asapp {

using mpi::CheckMpi;
using mpi::MpiCallLock;

namespace {

constexpr int kMessageChars = 256;
// Per-rank transport figures gathered beside the report: separator read stats, progress thread.
enum Extra { kReadPolls, kReadFresh, kReadAttempts, kReadOverlapped, kReadStale, kProgressCpu, kProgressWall, kExtras };

std::vector<double> TransportExtras(const mpi::MpiTransport& transport) {
  const mpi::SeqlockReadStats& s = transport.separator_read_stats();
  return {static_cast<double>(s.polls),      static_cast<double>(s.fresh),
          static_cast<double>(s.attempts),   static_cast<double>(s.overlapped),
          static_cast<double>(s.stale),      transport.progress().cpu_seconds(),
          transport.progress().wall_seconds()};
}

/// Displacements of a Gatherv from its counts; returns the total.
int Offsets(const std::vector<int>& counts, std::vector<int>* offsets) {
  int total = 0;
  offsets->assign(counts.size(), 0);
  for (std::size_t k = 0; k < counts.size(); ++k) {
    (*offsets)[k] = total;
    total += counts[k];
  }
  return total;
}

}  // namespace

/// Rank 0's samples of the global metrics, on its own thread.
class MpiTraceSampler {
 public:
  MpiTraceSampler(MpiSnapshot& snapshot, const LiftedProblem& problem, const std::vector<std::vector<std::size_t>>& columns,
                  int r, int d, const SolveOptions& options, const ProgressCallback& progress,
                  const mpi::MpiTransport& clock, double checkpoint_period, MpiTeam::Checkpoint checkpoint)
      : snapshot_(snapshot), problem_(problem), columns_(columns), d_(d), options_(options), progress_(progress),
        clock_(clock), checkpoint_period_(checkpoint_period), checkpoint_(std::move(checkpoint)),
        X_(Matrix::Zero(r, (d + 1) * static_cast<Index>(problem.num_poses()))) {
    thread_ = std::thread([this] { Run(); });
  }
  ~MpiTraceSampler() { Stop(); }
  std::vector<TraceSample> Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    return std::move(samples_);
  }

 private:
  void Run() {
    // Sample() is true once per trace instant that every rank has published (see mpi_snapshot.h).
    double next_progress = 0.0, next_checkpoint = checkpoint_period_;
    while (!stop_.load()) {
      std::uint64_t updates = 0;
      int done = 0;
      if (snapshot_.Sample(columns_, d_, &X_, &updates, &done)) {
        const double now = clock_.Now();
        samples_.push_back(EvaluateLifted(problem_, X_, now, updates));
        if (progress_ && options_.progress_period > 0.0 && now >= next_progress) {
          SolveProgress p;
          p.time_s = samples_.back().time_s;
          p.updates = updates;
          p.lifted_cost = samples_.back().lifted_cost;
          p.gradnorm = samples_.back().gradnorm;
          p.robots_done = done;
          progress_(p);
          next_progress = now + options_.progress_period;
        }
        if (checkpoint_ && checkpoint_period_ > 0.0 && now >= next_checkpoint) {
          checkpoint_(X_, now, updates);
          next_checkpoint = now + checkpoint_period_;
        }
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.001, 0.1 * options_.trace_period)));
    }
  }

  MpiSnapshot& snapshot_;
  const LiftedProblem& problem_;
  const std::vector<std::vector<std::size_t>>& columns_;
  int d_;
  const SolveOptions& options_;
  const ProgressCallback& progress_;
  const mpi::MpiTransport& clock_;
  double checkpoint_period_;
  MpiTeam::Checkpoint checkpoint_;
  Matrix X_;
  std::vector<TraceSample> samples_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

MpiTeam::MpiTeam(MPI_Comm comm, const PoseGraph* graph, const PoseGraph& own_graph, const LiftedProblem* problem,
                 const SolveOptions& options,
                 const mpi::MpiTransportOptions& transport_options, const ProgressCallback& progress,
                 const std::atomic<bool>* interrupt)
    : comm_(comm), graph_(graph), own_graph_(own_graph), problem_(problem), options_(options), transport_options_(transport_options),
      progress_(progress), interrupt_(interrupt) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &size_);
}

MpiTeam::~MpiTeam() = default;

TeamStepFacts MpiTeam::ShareStepFacts(const RobotView& view, double* measured_rate_hz) {
  const double rate = options_.Rate() == 0.0 ? CoreShare(size_) * MeasureStepRate(view, options_, 1000.0) : 0.0;
  double local[3] = {static_cast<double>(view.neighbours.size()), LocalGershgorinBound(view), rate};
  double team[3] = {0, 0, 0};
  {
    MpiCallLock lock;
    CheckMpi(MPI_Allreduce(local, team, 3, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce (step inputs)");
  }
  TeamStepFacts facts;
  facts.robots = size_;
  facts.rho = std::max(1.0, team[0]) / size_;
  facts.gershgorin_bound = team[1];
  *measured_rate_hz = team[2];
  return facts;
}

bool MpiTeam::ShareLift(int r, int d, Matrix* lift, std::string* /*error*/) {
  *lift = DrawTeamLift(options_, r, d);  // every rank draws; rank 0's wins
  MpiCallLock lock;
  CheckMpi(MPI_Bcast(lift->data(), static_cast<int>(lift->size()), MPI_DOUBLE, 0, comm_), "MPI_Bcast (lift)");
  return true;
}

bool MpiTeam::AllOk(bool ok, std::string* error) { return mpi::AllOk(comm_, ok, error); }

bool MpiTeam::LearnColumns(const Agent& agent, std::string* error) {
  std::vector<unsigned long long> ids;
  for (std::size_t i : agent.view().own_poses) ids.push_back(own_graph_.id(i));
  const int count = static_cast<int>(ids.size());
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets;
  std::vector<unsigned long long> all;
  {
    MpiCallLock lock;
    CheckMpi(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather (pose counts)");
    all.resize(static_cast<std::size_t>(std::max(Offsets(counts, &offsets), 1)));
    CheckMpi(MPI_Gatherv(ids.data(), count, MPI_UNSIGNED_LONG_LONG, all.data(), counts.data(), offsets.data(),
                         MPI_UNSIGNED_LONG_LONG, 0, comm_),
             "MPI_Gatherv (pose ids)");
  }
  if (rank_ != 0) return true;
  columns_.assign(static_cast<std::size_t>(size_), {});
  std::size_t owned = 0;
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    for (int j = 0; j < counts[k]; ++j) {
      const unsigned long long id = all[static_cast<std::size_t>(offsets[k] + j)];
      const long index = graph_->IndexOf(id);
      if (index < 0) {
        *error = "robot " + std::to_string(k) + " owns pose " + std::to_string(id) + ", which is not in the whole graph";
        return false;
      }
      columns_[k].push_back(static_cast<std::size_t>(index));
    }
    owned += columns_[k].size();
  }
  if (owned == graph_->num_poses()) return true;
  *error = "the robots own " + std::to_string(owned) + " poses, the whole graph has " + std::to_string(graph_->num_poses());
  return false;
}

Transport* MpiTeam::BeginLoop(Agent& agent, std::string* error) {
  if (!AllOk(LearnColumns(agent, error), error)) return nullptr;
  const RobotView& view = agent.view();
  const bool tracing = options_.trace_period > 0.0;
  mpi::MpiTransportOptions transport_options = transport_options_;
  if (agent.robust().enabled()) transport_options.max_edge_weights = view.shared_edges.size();  // owned ones at most
  // A loop after the staircase's change of rank reopens everything at the agent's new rank, on
  // the first loop's clock (process_verify.h).
  rank_r_ = agent.rank();
  sampler_.reset();
  snapshot_.reset();
  wire_.reset();
  lossy_.reset();
  transport_.reset();
  transport_ = std::make_unique<mpi::MpiTransport>(comm_, view.neighbours, view.separators.size(), rank_r_,
                                                   own_graph_.dim(), transport_options, std::chrono::steady_clock::now());
  snapshot_ = std::make_unique<MpiSnapshot>(comm_, agent, rank_r_, tracing);
  {
    MpiCallLock lock;
    CheckMpi(MPI_Barrier(comm_), "MPI_Barrier (start)");
  }
  if (!origin_) origin_ = std::chrono::steady_clock::now();
  transport_->SetClockOrigin(*origin_);
  // --drop-rate: what this rank receives passes a fault injector (--latency is the transport's own).
  if (options_.drop_rate > 0.0) lossy_.emplace(*transport_, LossOptions(options_, rank_));
  wire_.emplace(lossy_ ? static_cast<Transport&>(*lossy_) : *transport_, own_graph_);
  if (rank_ == 0 && tracing && problem_ != nullptr) {
    sampler_ = std::make_unique<MpiTraceSampler>(*snapshot_, *problem_, columns_, rank_r_, own_graph_.dim(),
                                                 options_, progress_, *transport_, checkpoint_period_, checkpoint_);
  }
  return &*wire_;
}

void MpiTeam::EachIteration(double /*now*/, Agent& agent, std::atomic<bool>* stop) {
  if (interrupt_ != nullptr && interrupt_->load(std::memory_order_relaxed) && !stop->load()) {
    transport_->RequestStop();
    stop->store(true);
  }
  if (transport_->peer_requested_stop()) stop->store(true);
  snapshot_->MaybePublish(agent, options_.trace_period);
}

void MpiTeam::EndLoop(const AgentLoopResult& loop) {
  if (loop.termination == TerminationReason::kInterrupted) transport_->RequestStop();
  if (sampler_) {
    const std::vector<TraceSample> loop_samples = sampler_->Stop();
    samples_.insert(samples_.end(), loop_samples.begin(), loop_samples.end());
  }
  sampler_.reset();
}

void MpiTeam::RoundSample(const SolveProgress& sample) {
  if (rank_ != 0 || !transport_ || !(options_.trace_period > 0.0)) return;
  const double now = transport_->Now();
  if (now < next_round_sample_) return;
  next_round_sample_ = now + options_.trace_period;
  TraceSample s;
  s.time_s = now;
  s.updates = samples_.empty() ? 0 : samples_.back().updates;  // rounds are not asynchronous updates
  s.lifted_cost = sample.lifted_cost;
  s.gradnorm = sample.gradnorm;
  samples_.push_back(s);
  if (progress_ && options_.progress_period > 0.0 && now >= next_round_progress_) {
    SolveProgress p = sample;
    p.time_s = now;
    p.updates = s.updates;
    progress_(p);
    next_round_progress_ = now + options_.progress_period;
  }
}

std::unique_ptr<CertificateLink> MpiTeam::OpenCertificateLink(const Agent& agent) {
  return std::make_unique<MpiCertificateLink>(comm_, agent.view(), own_graph_);
}

std::optional<TeamFinal> MpiTeam::Gather(const RobotFinal& mine) {
  std::vector<double> record = EncodeRobotReport(mine.report);
  const std::vector<double> extras = TransportExtras(*transport_);
  record.insert(record.end(), extras.begin(), extras.end());
  const int fields = static_cast<int>(record.size());
  char message[kMessageChars] = {};
  std::strncpy(message, mine.message.c_str(), kMessageChars - 1);
  const int count = static_cast<int>(mine.X.size());
  const bool root = rank_ == 0;
  std::vector<double> records(root ? static_cast<std::size_t>(size_ * fields) : 1), values;
  std::vector<char> messages(root ? static_cast<std::size_t>(size_ * kMessageChars) : 1);
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets;
  {
    MpiCallLock lock;
    CheckMpi(MPI_Gather(record.data(), fields, MPI_DOUBLE, records.data(), fields, MPI_DOUBLE, 0, comm_),
             "MPI_Gather (reports)");
    CheckMpi(MPI_Gather(message, kMessageChars, MPI_CHAR, messages.data(), kMessageChars, MPI_CHAR, 0, comm_),
             "MPI_Gather (messages)");
    CheckMpi(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather (sizes)");
    values.resize(static_cast<std::size_t>(std::max(Offsets(counts, &offsets), 1)));
    CheckMpi(MPI_Gatherv(mine.X.data(), count, MPI_DOUBLE, values.data(), counts.data(), offsets.data(), MPI_DOUBLE,
                         0, comm_),
             "MPI_Gatherv (poses)");
  }
  std::vector<std::vector<EdgeWeight>> owned, held;
  GatherWeights(mine.owned_weights, &owned);
  GatherWeights(mine.held_weights, &held);
  if (!root) return std::nullopt;
  TeamFinal team;
  team.trace = std::move(samples_);
  std::vector<double> extras_sum(kExtras, 0.0);
  const std::size_t report_size = RobotReportSize();
  for (int k = 0; k < size_; ++k) {
    const double* f = records.data() + static_cast<std::size_t>(k * fields);
    RobotFinal robot;
    std::string why;
    if (!DecodeRobotReport(f, report_size, &robot.report, &why)) {
      robot.report.termination = TerminationReason::kFailed;
      robot.message = "rank " + std::to_string(k) + " sent a bad report: " + why;
    } else {
      robot.message.assign(messages.data() + static_cast<std::size_t>(k * kMessageChars));
    }
    for (int e = 0; e < kExtras; ++e) extras_sum[static_cast<std::size_t>(e)] += f[report_size + static_cast<std::size_t>(e)];
    const auto& cols = columns_[static_cast<std::size_t>(k)];
    for (std::size_t index : cols) robot.pose_ids.push_back(graph_->id(index));
    robot.X = Eigen::Map<const Matrix>(values.data() + offsets[static_cast<std::size_t>(k)], rank_r_,
                                       counts[static_cast<std::size_t>(k)] / std::max(1, rank_r_));
    robot.owned_weights = std::move(owned[static_cast<std::size_t>(k)]);
    robot.held_weights = std::move(held[static_cast<std::size_t>(k)]);
    team.robots.push_back(std::move(robot));
  }
  LogTransportStats(extras_sum);
  return team;
}

void MpiTeam::GatherWeights(const std::vector<EdgeWeight>& mine, std::vector<std::vector<EdgeWeight>>* all) {
  // Endpoints and weights travel as two Gathervs: ids exactly (64-bit integers), weights as doubles.
  std::vector<unsigned long long> ids;
  std::vector<double> weights;
  for (const EdgeWeight& w : mine) {
    ids.push_back(w.i);
    ids.push_back(w.j);
    weights.push_back(w.weight);
  }
  const int count = static_cast<int>(weights.size());
  const bool root = rank_ == 0;
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets, id_counts, id_offsets;
  std::vector<unsigned long long> all_ids;
  std::vector<double> all_weights;
  {
    MpiCallLock lock;
    CheckMpi(MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_), "MPI_Gather (weight counts)");
    all_weights.resize(static_cast<std::size_t>(std::max(Offsets(counts, &offsets), 1)));
    for (int c : counts) id_counts.push_back(2 * c);
    all_ids.resize(static_cast<std::size_t>(std::max(Offsets(id_counts, &id_offsets), 1)));
    CheckMpi(MPI_Gatherv(weights.data(), count, MPI_DOUBLE, all_weights.data(), counts.data(), offsets.data(),
                         MPI_DOUBLE, 0, comm_),
             "MPI_Gatherv (weights)");
    CheckMpi(MPI_Gatherv(ids.data(), 2 * count, MPI_UNSIGNED_LONG_LONG, all_ids.data(), id_counts.data(),
                         id_offsets.data(), MPI_UNSIGNED_LONG_LONG, 0, comm_),
             "MPI_Gatherv (weight endpoints)");
  }
  if (!root) return;
  all->assign(static_cast<std::size_t>(size_), {});
  for (std::size_t k = 0; k < all->size(); ++k)
    for (int n = 0; n < counts[k]; ++n) {
      const std::size_t at = static_cast<std::size_t>(offsets[k] + n);
      const double w = all_weights[at];
      if (!(w >= 0.0 && w <= 1.0)) continue;  // checked like a peer's poses
      (*all)[k].push_back({all_ids[2 * at], all_ids[2 * at + 1], w});
    }
}

void MpiTeam::LogTransportStats(const std::vector<double>& e) const {
  char line[400];
  const double fresh = e[kReadFresh];
  std::snprintf(line, sizeof(line),
                "mpi: %d ranks, %s; separator reads %.0f polls, %.0f fresh, %.3f slot reads per fresh copy, "
                "%.0f overlapped a write, %.0f kept stale; progress thread %.2f%% of a core per rank",
                size_, mpi::ThreadLevelName(mpi::ProvidedThreadLevel()).c_str(), e[kReadPolls], fresh,
                fresh > 0.0 ? e[kReadAttempts] / fresh : 0.0, e[kReadOverlapped], e[kReadStale],
                e[kProgressWall] > 0.0 ? 100.0 * e[kProgressCpu] / e[kProgressWall] : 0.0);
  Log(LogLevel::kSummary, line);
}

}  // namespace asapp
