#include "asapp/graph/robot_graph.h"

#include <algorithm>
#include <set>

#include "asapp/common/errors.h"
#include "asapp/graph/symbol_key.h"

namespace asapp {

Partition PartitionByRobotLetters(const PoseGraph& graph, int num_robots) {
  if (!graph.HasSymbolKeys())
    throw InvalidInput("expected symbol keys (robot letter in the top 8 bits) in a per-robot graph, found plain ids");
  std::vector<int> owner;
  owner.reserve(graph.num_poses());
  for (std::uint64_t id : graph.ids()) {
    const int robot = SymbolLetter(id) - 'a';
    if (robot < 0 || robot >= num_robots)
      throw InvalidInput("expected robot letters a.." + std::string(1, static_cast<char>('a' + num_robots - 1)) +
                         " for a team of " + std::to_string(num_robots) + ", found key " + KeyToString(id));
    owner.push_back(robot);
  }
  return PartitionFromOwners(std::move(owner), num_robots);
}

RobotView MakeViewFromRobotGraph(const PoseGraph& robot_graph, int robot, int num_robots) {
  const Partition partition = PartitionByRobotLetters(robot_graph, num_robots);
  if (robot < 0 || robot >= num_robots || partition.poses_of_robot[static_cast<std::size_t>(robot)].empty())
    throw InvalidInput("expected poses of robot " + std::to_string(robot) + " (letter '" +
                       std::string(1, static_cast<char>('a' + robot)) + "') in the per-robot graph, found none");
  for (const RelativeMeasurement& m : robot_graph.measurements()) {
    if (partition.robot_of_pose[m.i] != robot && partition.robot_of_pose[m.j] != robot)
      throw InvalidInput("expected only measurements that touch robot " + std::to_string(robot) +
                         " in its per-robot graph, found " + KeyToString(robot_graph.id(m.i)) + " -> " +
                         KeyToString(robot_graph.id(m.j)));
  }
  return MakeRobotView(robot_graph, partition, robot);
}

PoseGraph ExtractRobotGraph(const PoseGraph& graph, const Partition& partition, int robot) {
  const RobotView view = MakeRobotView(graph, partition, robot);
  std::vector<std::size_t> keep(view.own_poses);
  keep.insert(keep.end(), view.neighbour_poses.begin(), view.neighbour_poses.end());
  std::sort(keep.begin(), keep.end());
  std::vector<std::uint64_t> ids;
  for (std::size_t k : keep) ids.push_back(graph.id(k));
  auto local = [&](std::size_t k) { return static_cast<std::size_t>(std::lower_bound(keep.begin(), keep.end(), k) - keep.begin()); };
  Measurements ms;
  for (const Measurements* list : {&view.private_edges, &view.shared_edges}) {
    for (RelativeMeasurement m : *list) {
      m.i = local(m.i);
      m.j = local(m.j);
      ms.push_back(m);
    }
  }
  PoseGraph out(graph.dim(), std::move(ids), std::move(ms));
  if (graph.has_initial_estimate()) {
    Poses init;
    for (std::size_t k : keep) init.push_back(graph.initial_estimate()[k]);
    out.set_initial_estimate(std::move(init));
  }
  return out;
}

}  // namespace asapp
