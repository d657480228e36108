/// \file
/// Which edges of a pose graph are odometry: the measurement between two consecutive poses of one
/// robot. Poses are indexed in ascending id order (pose_graph.h), so consecutive poses of a robot
/// are consecutive indices; with GTSAM symbol keys both ends must also carry the same robot letter
/// (the last pose of robot 'a' and the first of 'b' are neighbours in index order but not odometry).
/// Everything else is a loop closure. Used by the outlier-robust solver (solver/gnc.h: odometry is
/// trusted by default) and by PlantOutliers (graph/outliers.h: only loop closures are replaced).
#ifndef ASAPP_GRAPH_ODOMETRY_H_
#define ASAPP_GRAPH_ODOMETRY_H_

#include <cstddef>
#include <vector>

#include "asapp/graph/pose_graph.h"

namespace asapp {

/// The rule itself: poses i and j are consecutive indices and `same_robot` (both carry one robot
/// letter, or the graph has no symbol keys). For callers that know the robots but not the ids.
inline bool IsOdometryPair(std::size_t i, std::size_t j, bool same_robot) {
  return (i + 1 == j || j + 1 == i) && same_robot;
}

/// True when `m` (an edge of `graph`) joins consecutive poses of one robot (file comment).
bool IsOdometryEdge(const PoseGraph& graph, const RelativeMeasurement& m);

/// IsOdometryEdge for every measurement of `graph`, in edge order.
std::vector<bool> OdometryMask(const PoseGraph& graph);

}  // namespace asapp

#endif  // ASAPP_GRAPH_ODOMETRY_H_
