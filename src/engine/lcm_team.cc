// The lcm executor's collectives (see lcm_team.h).
#include "lcm_team.h"

#include "engine/lcm_certificate_link.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "asapp/common/logging.h"
#include "lcm_snapshot_trace.h"
#include "robot_report_codec.h"

namespace asapp {
namespace {

void Sleep(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, seconds))); }

std::string Prefix(int robot) { return "[lcm robot " + std::to_string(robot) + "] "; }

}  // namespace

LcmTeam::LcmTeam(std::unique_ptr<LcmTransport> lcm, const PoseGraph& graph, const TeamStepFacts& facts,
                 const SolveOptions& options, const LcmRunOptions& lcm_options, const LiftedProblem* problem,
                 const std::atomic<bool>* interrupt)
    : lcm_(std::move(lcm)), graph_(graph), facts_(facts), options_(options), lo_(lcm_options), problem_(problem),
      interrupt_(interrupt), robot_(options.robot) {
  record_.gather = lo_.gather;
  record_.snapshots = lo_.trace_snapshots;
  trace_snapshots_ = lo_.trace_snapshots;
  // --latency: what this robot receives is held back by a fault injector (loss is LcmTransport's
  // own, counted with its other receive counters).
  if (options.latency > 0.0) {
    FaultInjectionOptions f = LossOptions(options, robot_);
    f.drop_rate = 0.0;
    f.latency = options.latency;
    delayed_.emplace(*lcm_, f);
  }
  wire_.emplace(delayed_ ? static_cast<Transport&>(*delayed_) : *lcm_, graph);
}

LcmTeam::~LcmTeam() = default;

void LcmTeam::MaybeHello(double now) {
  if (now < next_hello_) return;
  lcm_->PublishHello(hello_);
  next_hello_ = now + lo_.hello_period;
}

TeamStepFacts LcmTeam::ShareStepFacts(const RobotView& view, double* measured_rate_hz) {
  hello_.num_poses = static_cast<int>(view.own_poses.size());
  hello_.neighbours = view.neighbours;
  hello_.gershgorin_bound = LocalGershgorinBound(view);
  *measured_rate_hz = options_.Rate() == 0.0 ? MeasureStepRate(view, options_, 1000.0) : 0.0;
  return facts_;
}

bool LcmTeam::ShareLift(int r, int d, Matrix* lift, std::string* error) {
  if (robot_ == 0) {
    *lift = DrawTeamLift(options_, r, d);
    record_.lift = *lift;
    return true;
  }
  const double t_start = lcm_->Now();
  for (;;) {
    const double now = lcm_->Now();
    MaybeHello(now);
    if (const auto team = lcm_->LatestTeam()) {
      *lift = team->lift;
      trace_snapshots_ = trace_snapshots_ || team->snapshots;  // robot 0's choice reaches the others
      return true;
    }
    const bool interrupted = interrupt_ != nullptr && interrupt_->load();
    if (interrupted || now - t_start >= options_.time_limit) {
      *error = "robot " + std::to_string(robot_) + " never heard robot 0 (the team's lift) within the time limit on " +
               lo_.url + ", team '" + lo_.team + "'";
      return false;
    }
    Sleep(0.01);
  }
}

bool LcmTeam::AllOk(bool ok, std::string* /*error*/) { return ok; }

Transport* LcmTeam::BeginLoop(Agent& agent, std::string* /*error*/) {
  const bool first = own_ids_.empty();
  if (first) {
    t_loop_ = lcm_->Now();
    clock_offset_ = SystemNow() - t_loop_;
    for (std::size_t p : agent.view().own_poses) own_ids_.push_back(graph_.id(p));
  } else {
    // A loop after the staircase's change of rank (process_verify.h): the transport and robot
    // 0's team record follow the agent's new rank; the team clock stays the first loop's.
    lcm_->SetRank(agent.rank());
    if (robot_ == 0 && record_.lift.rows() < agent.rank()) {
      Matrix lift = Matrix::Zero(agent.rank(), record_.lift.cols());
      lift.topRows(record_.lift.rows()) = record_.lift;
      record_.lift = lift;
      record_.anchor_valid = false;
    }
  }
  if (trace_snapshots_) {
    trace_ = std::make_unique<LcmSnapshotTrace>(graph_, options_.robots, agent.rank(), problem_);
    trace_->SetPoseOwners(owners_);
  }
  return &*wire_;
}

void LcmTeam::EachIteration(double now, Agent& agent, std::atomic<bool>* stop) {
  if (interrupt_ != nullptr && interrupt_->load()) stop->store(true);
  MaybeHello(now);
  if (robot_ == 0 && now >= next_team_) {
    Matrix X_a;
    agent.CopyState(&X_a);
    record_.anchor_valid = true;
    record_.anchor = X_a.leftCols(graph_.dim() + 1);
    lcm_->PublishTeam(record_);
    next_team_ = now + lo_.team_period;
  }
  if (trace_ && agent.aligned()) trace_->MaybePublish(*lcm_, robot_, agent, own_ids_, options_.trace_period);
  if (trace_ && robot_ == 0) trace_->Collect(*lcm_, options_.trace_period, &early_finals_);
  if (options_.progress_period > 0.0 && now >= next_progress_) PrintProgress(now, agent);
}

void LcmTeam::PrintProgress(double now, const Agent& agent) {
  std::ostringstream line;
  line << Prefix(robot_) << "t=" << now - t_loop_ << " s updates=" << agent.updates()
       << " local gradnorm=" << agent.last_gradnorm() << (agent.ready() ? "" : " (waiting for neighbours)")
       << (agent.done() ? " done" : "");
  if (trace_ && !trace_->samples().empty()) line << " team gradnorm=" << trace_->samples().back().gradnorm;
  Log(LogLevel::kSummary, line.str());
  next_progress_ = now + options_.progress_period;
}

void LcmTeam::RoundSample(const SolveProgress& sample) {
  const double now = lcm_->Now();
  if (robot_ == 0 && now >= next_round_sample_) {
    TraceSample t;
    t.time_s = TeamTime(now);
    t.updates = 0;  // rounds are not asynchronous updates
    t.lifted_cost = sample.lifted_cost;
    t.gradnorm = sample.gradnorm;
    round_samples_.push_back(t);
    next_round_sample_ = now + options_.trace_period;
  }
  if (!(options_.progress_period > 0.0) || now < next_round_progress_) return;
  next_round_progress_ = now + options_.progress_period;
  std::ostringstream line;
  line << Prefix(robot_) << "t=" << now - t_loop_ << " s rounds: iteration " << sample.refine_iteration << ", "
       << sample.refine_tcg << " tCG, team cost=" << sample.lifted_cost << " gradnorm=" << sample.gradnorm;
  if (sample.gnc_stage >= 0)
    line << ", gnc stage " << sample.gnc_stage << ", " << sample.gnc_rejected << " rejected, " << sample.gnc_settled
         << "/" << options_.robots << " settled, weighted cost=" << sample.weighted_cost;
  Log(LogLevel::kSummary, line.str());
}

void LcmTeam::EndLoop(const AgentLoopResult& /*loop*/) { lcm_->FlushSeparators(); }

LcmPoseSet LcmTeam::FinalSet(const RobotFinal& mine) const {
  LcmPoseSet s = OwnPoseSet(robot_, mine.pose_ids, mine.X, true, (trace_ ? trace_->grid() : 0) + 1);
  s.report = EncodeRobotReport(mine.report);
  s.owned_weights = mine.owned_weights;
  s.held_weights = mine.held_weights;
  return s;
}

std::optional<TeamFinal> LcmTeam::Gather(const RobotFinal& mine) {
  if (robot_ == 0) return GatherAsRobotZero(mine);
  WaitForRobotZero(mine);
  return std::nullopt;
}

std::unique_ptr<CertificateLink> LcmTeam::OpenCertificateLink(const Agent& agent) {
  LcmCertificateLinkOptions o;
  o.url = lo_.url;
  o.team = lo_.team;
  o.team_key = lo_.team_key;
  o.robot = robot_;
  o.num_robots = options_.robots;
  o.drop_rate = lo_.drop_rate;
  o.seed = options_.seed;
  std::string error;
  std::unique_ptr<LcmCertificateLink> link = LcmCertificateLink::Create(o, agent.view(), graph_, &error);
  if (!link) Log(LogLevel::kSummary, Prefix(robot_) + error);
  return link;
}

}  // namespace asapp
