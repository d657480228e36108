/// \file
/// Partition of a pose graph among robots, and what one robot knows of it (RobotView).
///
/// A robot owns a set of poses. An edge with both ends in one robot is private to it; an edge
/// between two robots is shared (an inter-robot loop closure). Own poses touched by a shared edge
/// are the robot's separators (public poses); all others are private and never leave the robot.
#ifndef ASAPP_GRAPH_PARTITION_H_
#define ASAPP_GRAPH_PARTITION_H_

#include <cstddef>
#include <vector>

#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Assignment of every pose to one robot 0..num_robots-1.
struct Partition {
  int num_robots = 0;                                 ///< Team size N.
  std::vector<int> robot_of_pose;                     ///< Owner of each pose (size n).
  std::vector<std::vector<std::size_t>> poses_of_robot;  ///< Ascending global indices per robot.
  std::vector<std::size_t> local_index;               ///< Position of each pose inside its robot.
  std::vector<char> robot_letters;                    ///< Symbol-key letter per robot, 0 if none.
};

/// A partition from each pose's owner (every owner in 0..num_robots-1).
Partition PartitionFromOwners(std::vector<int> robot_of_pose, int num_robots);

/// Splits indices 0..n-1 into `num_robots` contiguous blocks whose sizes differ by at most one
/// (the paper's setup). Throws InvalidInput unless 1 <= num_robots <= num_poses.
Partition PartitionContiguous(std::size_t num_poses, int num_robots);

/// One robot per distinct symbol-key letter, in ascending letter order. Throws InvalidInput if the
/// graph does not use symbol keys.
Partition PartitionBySymbolKeys(const PoseGraph& graph);

/// By symbol keys when the graph has them (then `num_robots` must be 0 or the number of letters),
/// else contiguous blocks. Throws InvalidInput with the reason on a mismatch.
Partition PartitionGraph(const PoseGraph& graph, int num_robots);

/// What robot `robot` knows: its poses, its measurements, and the ids of neighbours' separators.
struct RobotView {
  int robot = 0;                           ///< This robot.
  int dim = 0;                             ///< d.
  std::vector<std::size_t> own_poses;      ///< Global indices of its poses, ascending.
  Measurements private_edges;              ///< Both ends own (global indices).
  Measurements shared_edges;               ///< One end own, the other a neighbour's.
  std::vector<std::size_t> separators;     ///< Own poses touched by a shared edge, ascending.
  std::vector<std::size_t> neighbour_poses;  ///< Neighbours' poses in shared edges, ascending.
  std::vector<int> neighbours;             ///< Robots it shares an edge with, ascending.
  std::vector<int> neighbour_pose_owner;   ///< Owner of each neighbour_poses entry.
};

/// Builds robot `robot`'s view of `graph` under `partition`.
RobotView MakeRobotView(const PoseGraph& graph, const Partition& partition, int robot);

}  // namespace asapp

#endif  // ASAPP_GRAPH_PARTITION_H_
