// The end of an lcm team's run (see lcm_team.h "gather"): robot 0 collects, the others hand over.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "asapp/common/logging.h"
#include "asapp/geometry/rounding.h"
#include "asapp/solver/tls_weights.h"
#include "lcm_team.h"
#include "robot_report_codec.h"

namespace asapp {
namespace {

void Sleep(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, seconds))); }

/// A final set whose edges among its own poses fit this many times worse than robot 0's own do
/// (median squared residual per edge: outliers of a robust run do not move it) is ignored: it
/// was not optimised (docs/SECURITY.md).
constexpr double kPrivateResidualFactor = 100.0;
/// ... and above this (a squared residual of a few standard deviations; noise-free data fit ~0).
constexpr double kPrivateResidualFloor = 10.0;

/// Median squared residual (solver/tls_weights.h) of the graph's edges between poses of one set,
/// rounded at its first pose (residuals do not depend on the frame); negative without such edges.
double PrivateResidualMedian(const PoseGraph& graph, const std::vector<std::uint64_t>& ids, const Matrix& X) {
  if (ids.empty() || X.cols() != (graph.dim() + 1) * static_cast<Index>(ids.size())) return -1.0;
  std::map<std::size_t, std::size_t> local;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const long index = graph.IndexOf(ids[k]);
    if (index >= 0) local[static_cast<std::size_t>(index)] = k;
  }
  const Poses poses = RoundWithAnchor(X, graph.dim());
  std::vector<double> r2;
  for (const RelativeMeasurement& m : graph.measurements()) {
    const auto i = local.find(m.i), j = local.find(m.j);
    if (i != local.end() && j != local.end()) r2.push_back(EdgeResidualSq(m, poses[i->second], poses[j->second]));
  }
  if (r2.empty()) return -1.0;
  std::nth_element(r2.begin(), r2.begin() + static_cast<std::ptrdiff_t>(r2.size() / 2), r2.end());
  return r2[r2.size() / 2];
}

std::string Prefix(int robot) { return "[lcm robot " + std::to_string(robot) + "] "; }

/// Robot 0's judgement of a final set that passed AcceptFinal (docs/SECURITY.md): with a trace,
/// it must fit the last evaluated snapshot; always, its own edges must fit about as well as robot
/// 0's do (`own_median`, negative: no comparison). False with *why otherwise.
bool FinalIsPlausible(const LcmPoseSet& s, const PoseGraph& graph, const LcmSnapshotTrace* trace, double own_median,
                      std::string* why) {
  double cost = 0.0, base = 0.0;
  if (trace != nullptr && !trace->FinalFits(s, kGatheredCostTolerance, &cost, &base)) {
    *why = "they raise the team's last evaluated lifted cost from " + std::to_string(base) + " to " +
           std::to_string(cost) + " (forged or corrupted?)";
    return false;
  }
  const double median = PrivateResidualMedian(graph, s.pose_ids, s.values);
  if (own_median >= 0.0 && median > std::max(kPrivateResidualFactor * own_median, kPrivateResidualFloor)) {
    *why = "their own edges fit " + std::to_string(median / own_median) +
           " times worse than robot 0's (median squared residual; forged or corrupted?)";
    return false;
  }
  return true;
}

/// A final set robot 0 can use: a record that decodes, poses the graph has and (with `owners`)
/// that belong to the sender, every one of them.
std::optional<RobotFinal> AcceptFinal(const LcmPoseSet& s, const PoseGraph& graph, const Partition* owners,
                                      std::string* why) {
  RobotFinal f;
  if (!DecodeRobotReport(s.report.data(), s.report.size(), &f.report, why)) return std::nullopt;
  for (std::uint64_t id : s.pose_ids) {
    const long index = graph.IndexOf(id);
    if (index < 0) {
      *why = "pose " + std::to_string(id) + " is not in the whole graph";
      return std::nullopt;
    }
    if (owners != nullptr && owners->robot_of_pose[static_cast<std::size_t>(index)] != s.robot) {
      *why = "pose " + std::to_string(id) + " belongs to robot " +
             std::to_string(owners->robot_of_pose[static_cast<std::size_t>(index)]);
      return std::nullopt;
    }
  }
  if (owners != nullptr && s.pose_ids.size() != owners->poses_of_robot[static_cast<std::size_t>(s.robot)].size()) {
    *why = std::to_string(s.pose_ids.size()) + " poses, the robot owns " +
           std::to_string(owners->poses_of_robot[static_cast<std::size_t>(s.robot)].size());
    return std::nullopt;
  }
  f.pose_ids = s.pose_ids;
  f.X = s.values;
  f.owned_weights = s.owned_weights;
  f.held_weights = s.held_weights;
  return f;
}

}  // namespace

std::optional<TeamFinal> LcmTeam::GatherAsRobotZero(const RobotFinal& mine) {
  const int robots = options_.robots;
  record_.anchor_valid = true;
  record_.anchor_final = true;
  record_.anchor = mine.X.leftCols(graph_.dim() + 1);
  anchor_ = record_.anchor;
  anchor_final_ = true;
  std::vector<std::optional<RobotFinal>> finals(static_cast<std::size_t>(robots));
  finals[0] = mine;
  const double t_end = lcm_->Now();
  const double deadline = lo_.gather ? lo_.gather_timeout + lo_.final_linger : lo_.final_linger;
  std::optional<double> complete_at;
  int ignored = 0;  // final sets refused (logged the first few)
  const double own_median = PrivateResidualMedian(graph_, mine.pose_ids, mine.X);
  for (;;) {
    const double now = lcm_->Now();
    if (lo_.gather) {
      std::vector<LcmPoseSet> sets = lcm_->TakePoseSets();
      sets.insert(sets.end(), early_finals_.begin(), early_finals_.end());
      early_finals_.clear();
      for (const LcmPoseSet& s : sets) {
        if (!s.final || finals[static_cast<std::size_t>(s.robot)]) continue;
        std::string why;
        std::optional<RobotFinal>& slot = finals[static_cast<std::size_t>(s.robot)];
        slot = AcceptFinal(s, graph_, owners_, &why);
        if (slot && !FinalIsPlausible(s, graph_, trace_.get(), own_median, &why)) slot.reset();  // wait for another
        if (slot) {
          record_.gathered.push_back(s.robot);
        } else {
          if (++ignored <= 5)
            Log(LogLevel::kSummary, Prefix(0) + "ignored robot " + std::to_string(s.robot) + "'s final poses: " + why);
        }
      }
      std::sort(record_.gathered.begin(), record_.gathered.end());
      if (!complete_at && static_cast<int>(record_.gathered.size()) == robots - 1) complete_at = now;
    } else if (!complete_at) {
      complete_at = now;
    }
    lcm_->PublishTeam(record_);
    MaybeHello(now);
    if (complete_at && now - *complete_at >= lo_.final_linger) break;
    if (now - t_end >= deadline) break;
    if (interrupt_ != nullptr && interrupt_->load() && now - t_end >= 0.2) break;
    Sleep(0.05);
  }
  if (!lo_.gather) return std::nullopt;
  for (int a = 1; a < robots; ++a)
    if (!finals[static_cast<std::size_t>(a)]) missing_.push_back(a);
  if (!missing_.empty()) {
    std::ostringstream m;
    m << "gather incomplete after " << lo_.gather_timeout << " s: no final poses from robot(s)";
    for (int a : missing_) m << ' ' << a;
    Log(LogLevel::kSummary, Prefix(0) + m.str());
    return std::nullopt;
  }
  TeamFinal team;
  for (auto& f : finals) team.robots.push_back(std::move(*f));
  if (trace_) team.trace = trace_->samples();
  team.trace.insert(team.trace.end(), round_samples_.begin(), round_samples_.end());
  std::stable_sort(team.trace.begin(), team.trace.end(),
                   [](const TraceSample& a, const TraceSample& b) { return a.time_s < b.time_s; });
  return team;
}

void LcmTeam::WaitForRobotZero(const RobotFinal& mine) {
  const LcmPoseSet own_final = FinalSet(mine);
  const double t_end = lcm_->Now();
  std::optional<LcmTeamRecord> team;
  bool gather = lo_.gather;
  auto acked = [&] { return team && std::binary_search(team->gathered.begin(), team->gathered.end(), robot_); };
  for (;;) {
    const double now = lcm_->Now();
    team = lcm_->LatestTeam();
    gather = gather || (team && team->gather);
    if (team && team->anchor_final && (!gather || acked())) break;
    if (now - t_end >= std::max(lo_.anchor_wait, gather ? lo_.gather_timeout : 0.0)) break;
    if (interrupt_ != nullptr && interrupt_->load() && now - t_end >= 0.2) break;
    if (gather) lcm_->PublishPoseSet(own_final);
    MaybeHello(now);
    Sleep(0.1);
  }
  if (gather && !acked()) Log(LogLevel::kSummary, Prefix(robot_) + "robot 0 did not acknowledge this robot's final poses");
  if (team && team->anchor_valid) {
    anchor_ = team->anchor;
    anchor_final_ = team->anchor_final;
    if (!anchor_final_) Log(LogLevel::kSummary, Prefix(robot_) + "no final anchor from robot 0: rounding with its latest");
  }
}

}  // namespace asapp
