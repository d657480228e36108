/// \file
/// Pieces of the distributed initialisations that one robot computes from what it knows.
///
/// - OdometryTreeEstimate: the robot's own trajectory in its own frame (first own pose at the
///   identity) by composing its private measurements along a spanning tree that prefers odometry
///   edges (k, k+1), so on a plain odometry chain it is dead reckoning.
/// - Spanning-tree alignment (DESIGN.md, engine issue): a robot joins the team frame through the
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

/// Own poses from a warm-start estimate of the whole graph (global index order).
Poses EstimateFromGlobal(const RobotView& view, const Poses& global);

/// Index of the candidate with the most agreeing candidates: two agree when their rotations are
/// within `max_angle_rad` and translations within `max_distance`. Ties: lowest index.
std::size_t ChooseByAgreement(const Poses& candidates, double max_angle_rad, double max_distance);

/// Median length of the robot's odometry translations (a length scale for agreement), > 0.
double TypicalStepLength(const RobotView& view);

}  // namespace asapp

#endif  // ASAPP_AGENT_LOCAL_INITIALIZATION_H_
