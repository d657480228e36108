/// \file
/// Pieces of the distributed initialisations that one robot computes from what it knows.
///
/// - OdometryTreeEstimate: the robot's own trajectory in its own frame (first own pose at the
///   identity) by composing its private measurements along a spanning tree that prefers odometry
///   edges (k, k+1), so on a plain odometry chain it is dead reckoning.
/// - Spanning-tree alignment (docs/DESIGN.md "Initialisation"): a robot joins the team frame through the
///   shared loop closures with already aligned neighbours. Each closure (i own, j neighbour) gives
///   one candidate T_team_local = T_team_j * T_ji * T_local_i^{-1}; ChooseByAgreement picks the
///   candidate that most other candidates agree with, so one bad closure cannot break it.
#ifndef ASAPP_AGENT_LOCAL_INITIALIZATION_H_
#define ASAPP_AGENT_LOCAL_INITIALIZATION_H_

#include <vector>

#include "asapp/geometry/pose.h"
#include "asapp/graph/partition.h"

namespace asapp {

/// Own poses (in view.own_poses order) from the private measurements, root at the identity.
/// Poses not reachable through private edges stay at the identity.
Poses OdometryTreeEstimate(const RobotView& view);

/// Own poses (in view.own_poses order) by a chordal solve of the private measurements (rotations
/// by relaxed least squares projected to SO(d), then translations), first own pose at the
/// identity; falls back to OdometryTreeEstimate if the solve fails.
Poses LocalChordalEstimate(const RobotView& view);

/// Own poses from a warm-start estimate of the whole graph (global index order).
Poses EstimateFromGlobal(const RobotView& view, const Poses& global);

/// Index of the candidate with the most agreeing candidates: two agree when their rotations are
/// within `max_angle_rad` and translations within `max_distance`. Ties: lowest index.
std::size_t ChooseByAgreement(const Poses& candidates, double max_angle_rad, double max_distance);

/// The transform T_team_local that joins a robot to the team frame from its closures: closure e
/// says own pose e is `implied[e]` in the team frame while it is `local[e]` in the robot's frame.
/// Each closure proposes T_e = implied[e] * local[e]^{-1}; a proposal's inliers are the closures
/// it explains at their own pose (rotation within max_angle_rad, position within max_distance),
/// which removes the lever arm of comparing transforms at the origin. The proposal with most
/// inliers wins (ties: lowest index), then T is refitted to all its inliers (rigid alignment of
/// the local poses onto the implied ones), so one bad closure cannot break it.
/// When `inliers` is not null it receives the closures the result was fitted to.
Pose AlignByAgreement(const Poses& implied, const Poses& local, double max_angle_rad, double max_distance,
                      std::vector<std::size_t>* inliers = nullptr);

/// A joining robot's frame in the lifted space: own pose k becomes [F R_k, F t_k + c] with F
/// r x d (orthonormal columns) and c in R^r. Fitted to closures that give own poses in the lifted
/// space (`implied[e]`, r x (d+1): a neighbour's lifted value times the measurement): F is the
/// Stiefel projection of sum_e Y_e R_e^T, c the mean of p_e - F t_e over `use`. Needed once the
/// neighbours optimise: their lifted values leave the lift's column space, and joining through
/// the lift would put the robot in another lifted frame than theirs, an error ASAPP removes only
/// slowly.
struct LiftedFrame {
  Matrix F;  ///< r x d
  Vector c;  ///< r
};
LiftedFrame FitLiftedFrame(const std::vector<Matrix>& implied, const Poses& local, const std::vector<std::size_t>& use);

/// Median length of the robot's odometry translations (a length scale for agreement), > 0.
double TypicalStepLength(const RobotView& view);

}  // namespace asapp

#endif  // ASAPP_AGENT_LOCAL_INITIALIZATION_H_
