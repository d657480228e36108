#include "asapp/graph/partition.h"

#include <algorithm>
#include <map>
#include <set>

#include "asapp/common/check.h"
#include "asapp/common/errors.h"
#include "asapp/graph/symbol_key.h"

namespace asapp {
namespace {

void FillIndex(Partition& p) {
  p.poses_of_robot.assign(static_cast<std::size_t>(p.num_robots), {});
  p.local_index.assign(p.robot_of_pose.size(), 0);
  for (std::size_t k = 0; k < p.robot_of_pose.size(); ++k) {
    auto& list = p.poses_of_robot[static_cast<std::size_t>(p.robot_of_pose[k])];
    p.local_index[k] = list.size();
    list.push_back(k);
  }
}

}  // namespace

Partition PartitionFromOwners(std::vector<int> robot_of_pose, int num_robots) {
  Partition p;
  p.num_robots = num_robots;
  p.robot_of_pose = std::move(robot_of_pose);
  for (int r : p.robot_of_pose) ASAPP_CHECK(r >= 0 && r < num_robots) << "owner " << r << " out of range";
  FillIndex(p);
  return p;
}

Partition PartitionContiguous(std::size_t num_poses, int num_robots) {
  if (num_robots < 1) throw InvalidInput("expected at least 1 robot, found '" + std::to_string(num_robots) + "'");
  if (static_cast<std::size_t>(num_robots) > num_poses) {
    throw InvalidInput("expected at most " + std::to_string(num_poses) + " robots for a graph of " +
                       std::to_string(num_poses) + " poses, found '" + std::to_string(num_robots) + "'");
  }
  Partition p;
  p.num_robots = num_robots;
  p.robot_of_pose.resize(num_poses);
  p.robot_letters.assign(static_cast<std::size_t>(num_robots), 0);
  const std::size_t N = static_cast<std::size_t>(num_robots);
  for (std::size_t a = 0; a < N; ++a) {
    const std::size_t begin = a * num_poses / N, end = (a + 1) * num_poses / N;
    for (std::size_t k = begin; k < end; ++k) p.robot_of_pose[k] = static_cast<int>(a);
  }
  FillIndex(p);
  return p;
}

Partition PartitionBySymbolKeys(const PoseGraph& graph) {
  if (!graph.HasSymbolKeys()) throw InvalidInput("expected symbol keys (robot letter in the top 8 bits), found plain ids");
  std::map<char, int> robot_of_letter;
  for (std::uint64_t id : graph.ids()) robot_of_letter.emplace(SymbolLetter(id), 0);
  Partition p;
  for (auto& [letter, robot] : robot_of_letter) {
    robot = p.num_robots++;
    p.robot_letters.push_back(letter);
  }
  p.robot_of_pose.reserve(graph.num_poses());
  for (std::uint64_t id : graph.ids()) p.robot_of_pose.push_back(robot_of_letter.at(SymbolLetter(id)));
  FillIndex(p);
  return p;
}

Partition PartitionGraph(const PoseGraph& graph, int num_robots) {
  if (graph.HasSymbolKeys()) {
    Partition p = PartitionBySymbolKeys(graph);
    if (num_robots != 0 && num_robots != p.num_robots) {
      throw InvalidInput("expected --robots " + std::to_string(p.num_robots) +
                         " (the graph's symbol keys name that many robots), found '" +
                         std::to_string(num_robots) + "'");
    }
    return p;
  }
  return PartitionContiguous(graph.num_poses(), num_robots);
}

RobotView MakeRobotView(const PoseGraph& graph, const Partition& partition, int robot) {
  ASAPP_CHECK(robot >= 0 && robot < partition.num_robots) << "robot " << robot << " out of range";
  ASAPP_CHECK(partition.robot_of_pose.size() == graph.num_poses()) << "partition does not match graph";
  RobotView view;
  view.robot = robot;
  view.dim = graph.dim();
  view.own_poses = partition.poses_of_robot[static_cast<std::size_t>(robot)];
  std::set<std::size_t> separators, neighbour_poses;
  std::set<int> neighbours;
  for (const RelativeMeasurement& m : graph.measurements()) {
    const int ri = partition.robot_of_pose[m.i], rj = partition.robot_of_pose[m.j];
    if (ri != robot && rj != robot) continue;
    if (ri == rj) {
      view.private_edges.push_back(m);
      continue;
    }
    view.shared_edges.push_back(m);
    const std::size_t own = ri == robot ? m.i : m.j, other = ri == robot ? m.j : m.i;
    separators.insert(own);
    neighbour_poses.insert(other);
    neighbours.insert(ri == robot ? rj : ri);
  }
  view.separators.assign(separators.begin(), separators.end());
  view.neighbour_poses.assign(neighbour_poses.begin(), neighbour_poses.end());
  view.neighbours.assign(neighbours.begin(), neighbours.end());
  for (std::size_t k : view.neighbour_poses) view.neighbour_pose_owner.push_back(partition.robot_of_pose[k]);
  return view;
}

}  // namespace asapp
