/// \file
/// LcmSnapshotTrace: the global trace of an lcm team under --trace-snapshots (an evaluation mode
/// that shares lifted poses, i.e. private ones, for measurement only). Internal to the engine.
#ifndef ASAPP_ENGINE_LCM_SNAPSHOT_TRACE_H_
#define ASAPP_ENGINE_LCM_SNAPSHOT_TRACE_H_

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

#include "asapp/agent/agent.h"
#include "engine/agent_setup.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/lifted_problem.h"
#include "asapp/transport/lcm_transport.h"

namespace asapp {

/// Seconds since the epoch (the lcm team's clock).
inline double SystemNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// A robot's lifted poses as a pose set.
inline LcmPoseSet OwnPoseSet(int robot, const std::vector<std::uint64_t>& ids, const Matrix& X, bool final, std::uint64_t seq) {
  LcmPoseSet s;
  s.robot = robot;
  s.final = final;
  s.sequence = seq;
  s.pose_ids = ids;
  s.values = X;
  return s;
}


/// --trace-snapshots: every robot publishes its lifted poses at the instants of a grid on the
/// system clock, tagged with the grid index; robot 0 evaluates an index once every robot's
/// snapshot of it arrived, so the state it scores is one instant's, not a mix of robot states up
/// to a trace period apart (which inflates the gradnorm of a moving team).
class LcmSnapshotTrace {
 public:
  LcmSnapshotTrace(const PoseGraph& graph, int robots, int r, const LiftedProblem* problem)
      : graph_(graph), problem_(problem), sets_(static_cast<std::size_t>(robots)),
        X_(Matrix::Zero(r, (graph.dim() + 1) * static_cast<Index>(graph.num_poses()))), have_(graph.num_poses(), false) {}

  /// Publishes (or, on robot 0, keeps) this robot's snapshot when a new grid instant began.
  void MaybePublish(LcmTransport& lcm, int robot, const Agent& agent, const std::vector<std::uint64_t>& ids,
                    double period) {
    const auto grid = static_cast<std::uint64_t>(std::floor(SystemNow() / period));
    if (grid <= grid_) return;
    grid_ = grid;
    agent.CopyState(&state_);
    LcmPoseSet own = OwnPoseSet(robot, ids, state_, false, grid);
    if (robot == 0) {
      Add(own);
    } else {
      lcm.PublishPoseSet(own);
    }
  }

  /// Robot 0: takes what arrived (finals go to `finals`) and evaluates a complete instant.
  void Collect(LcmTransport& lcm, double period, std::vector<LcmPoseSet>* finals) {
    for (LcmPoseSet& s : lcm.TakePoseSets()) {
      if (s.final) {
        finals->push_back(std::move(s));
      } else {
        Add(s);
      }
    }
    const bool complete = std::all_of(have_.begin(), have_.end(), [](bool h) { return h; });
    const std::uint64_t g = sets_[0] ? *sets_[0] : 0;
    const bool same = complete && std::all_of(sets_.begin(), sets_.end(), [g](const auto& s) { return s && *s == g; });
    if (same && g > evaluated_) {
      evaluated_ = g;
      samples_.push_back(EvaluateLifted(*problem_, X_, static_cast<double>(g) * period, 0));
      last_X_ = X_;
    }
  }

  std::uint64_t grid() const { return grid_; }
  const std::vector<TraceSample>& samples() const { return samples_; }

  /// Robot 0 with the whole graph: snapshots naming poses of another robot than their sender are
  /// ignored (docs/SECURITY.md). Must outlive the trace.
  void SetPoseOwners(const Partition* owners) { owners_ = owners; }

  /// A final set that, put into the last evaluated instant, raises its lifted cost by more than
  /// `tolerance` (relative) does not fit: the robots only descend from there. Before any instant
  /// was complete, the newest snapshot of every robot stands in for it, with the looser
  /// kMixedTolerance (its robots' states are up to a trace period apart). *cost gets the cost
  /// with the set; *base the one without. True when there is nothing to compare with.
  bool FinalFits(const LcmPoseSet& s, double tolerance, double* cost, double* base) const {
    if (problem_ == nullptr) return true;
    const bool evaluated = !samples_.empty();
    if (!evaluated && !std::all_of(have_.begin(), have_.end(), [](bool h) { return h; })) return true;
    Matrix X = evaluated ? last_X_ : X_;
    *base = evaluated ? samples_.back().lifted_cost : problem_->Cost(X_);
    const Index b = graph_.dim() + 1;
    for (std::size_t k = 0; k < s.pose_ids.size(); ++k) {
      const long index = graph_.IndexOf(s.pose_ids[k]);
      if (index < 0) return false;
      X.middleCols(static_cast<Index>(index) * b, b) = s.values.middleCols(static_cast<Index>(k) * b, b);
    }
    *cost = problem_->Cost(X);
    return *cost <= *base + (evaluated ? tolerance : kMixedTolerance) * std::abs(*base) + 1e-9;
  }
  static constexpr double kMixedTolerance = 0.5;

 private:
  void Add(const LcmPoseSet& s) {
    const Index b = graph_.dim() + 1;
    std::vector<long> index;
    for (std::uint64_t id : s.pose_ids) {
      index.push_back(graph_.IndexOf(id));
      if (index.back() < 0) return;  // names a pose the graph lacks: ignored
      if (owners_ != nullptr && owners_->robot_of_pose[static_cast<std::size_t>(index.back())] != s.robot) return;
    }
    for (std::size_t k = 0; k < index.size(); ++k) {
      X_.middleCols(static_cast<Index>(index[k]) * b, b) = s.values.middleCols(static_cast<Index>(k) * b, b);
      have_[static_cast<std::size_t>(index[k])] = true;
    }
    sets_[static_cast<std::size_t>(s.robot)] = s.sequence;
  }

  const PoseGraph& graph_;
  const LiftedProblem* problem_;
  const Partition* owners_ = nullptr;
  std::vector<std::optional<std::uint64_t>> sets_;  // newest instant per robot
  Matrix X_, state_, last_X_;
  std::vector<bool> have_;
  std::uint64_t grid_ = 0, evaluated_ = 0;
  std::vector<TraceSample> samples_;  // system-clock times
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_LCM_SNAPSHOT_TRACE_H_
