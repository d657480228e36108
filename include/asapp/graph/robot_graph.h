/// \file
/// Per-robot graphs (docs/INTERFACES.md "Files", `--robot-graph`): what one robot's process needs and
/// nothing more, its own measurements and its inter-robot edges, in g2o with symbol keys so that
/// every pose's owner is known. Robot K owns the poses of letter 'a' + K (the letters a, b, c, ...
/// of a team's full graph, whose robots are numbered in ascending letter order).
///
/// Pose indices of a per-robot graph are its own (positions among its vertex ids), so processes
/// name poses to each other by vertex id on the wire (transport/id_translation.h).
#ifndef ASAPP_GRAPH_ROBOT_GRAPH_H_
#define ASAPP_GRAPH_ROBOT_GRAPH_H_

#include "asapp/graph/partition.h"
#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Owner of each pose of a (full or per-robot) graph with symbol keys: letter - 'a'. Throws
/// InvalidInput for plain ids or a letter outside the team of `num_robots`.
Partition PartitionByRobotLetters(const PoseGraph& graph, int num_robots);

/// Robot `robot`'s view of its per-robot graph. Throws InvalidInput when the file holds
/// measurements that do not touch the robot, or none of its poses.
RobotView MakeViewFromRobotGraph(const PoseGraph& robot_graph, int robot, int num_robots);

/// Robot `robot`'s per-robot graph cut from a full graph (its poses, the neighbour poses of its
/// shared edges, the measurements touching it); write it with WriteG2o.
PoseGraph ExtractRobotGraph(const PoseGraph& graph, const Partition& partition, int robot);

}  // namespace asapp

#endif  // ASAPP_GRAPH_ROBOT_GRAPH_H_
