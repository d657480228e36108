#include "asapp/agent/local_initialization.h"

#include <algorithm>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "asapp/common/check.h"
#include "asapp/geometry/rotation.h"

namespace asapp {
namespace {

Pose MeasurementPose(const RelativeMeasurement& m) { return Pose{m.R, m.t}; }

}  // namespace

Poses OdometryTreeEstimate(const RobotView& view) {
  const std::size_t n = view.own_poses.size();
  ASAPP_CHECK(n > 0) << "robot owns no poses";
  std::unordered_map<std::size_t, std::size_t> local;
  for (std::size_t k = 0; k < n; ++k) local.emplace(view.own_poses[k], k);
  // Kruskal: odometry edges (consecutive local indices) first, then the others, in file order.
  std::vector<std::size_t> order(view.private_edges.size());
  std::iota(order.begin(), order.end(), 0);
  auto is_odometry = [&](std::size_t e) {
    const RelativeMeasurement& m = view.private_edges[e];
    const std::size_t a = local.at(m.i), b = local.at(m.j);
    return a + 1 == b || b + 1 == a;
  };
  std::stable_partition(order.begin(), order.end(), is_odometry);
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&parent](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::vector<std::size_t>> tree(n);  // adjacency: edge ids
  for (std::size_t e : order) {
    const RelativeMeasurement& m = view.private_edges[e];
    const std::size_t a = find(local.at(m.i)), b = find(local.at(m.j));
    if (a == b) continue;
    parent[a] = b;
    tree[local.at(m.i)].push_back(e);
    tree[local.at(m.j)].push_back(e);
  }
  // Compose from the root (local pose 0) breadth first.
  const int d = view.dim;
  Poses poses(n, Pose::Identity(d));
  std::vector<bool> seen(n, false);
  std::queue<std::size_t> queue;
  queue.push(0);
  seen[0] = true;
  while (!queue.empty()) {
    const std::size_t u = queue.front();
    queue.pop();
    for (std::size_t e : tree[u]) {
      const RelativeMeasurement& m = view.private_edges[e];
      const std::size_t a = local.at(m.i), b = local.at(m.j);
      const std::size_t v = a == u ? b : a;
      if (seen[v]) continue;
      seen[v] = true;
      // T_j = T_i * T_ij; T_i = T_j * T_ij^{-1}.
      poses[v] = a == u ? poses[u] * MeasurementPose(m) : poses[u] * MeasurementPose(m).Inverse();
      queue.push(v);
    }
  }
  return poses;
}

Poses EstimateFromGlobal(const RobotView& view, const Poses& global) {
  Poses poses;
  poses.reserve(view.own_poses.size());
  for (std::size_t k : view.own_poses) {
    ASAPP_CHECK(k < global.size()) << "estimate has no pose " << k;
    poses.push_back(global[k]);
  }
  return poses;
}

std::size_t ChooseByAgreement(const Poses& candidates, double max_angle_rad, double max_distance) {
  ASAPP_CHECK(!candidates.empty()) << "no alignment candidates";
  std::size_t best = 0, best_support = 0;
  for (std::size_t a = 0; a < candidates.size(); ++a) {
    std::size_t support = 0;
    for (const Pose& b : candidates) {
      if (GeodesicAngle(candidates[a].R, b.R) <= max_angle_rad && (candidates[a].t - b.t).norm() <= max_distance)
        ++support;
    }
    if (support > best_support) {
      best = a;
      best_support = support;
    }
  }
  return best;
}

double TypicalStepLength(const RobotView& view) {
  std::vector<double> lengths;
  for (const RelativeMeasurement& m : view.private_edges) lengths.push_back(m.t.norm());
  if (lengths.empty())
    for (const RelativeMeasurement& m : view.shared_edges) lengths.push_back(m.t.norm());
  if (lengths.empty()) return 1.0;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  return std::max(lengths[lengths.size() / 2], 1e-3);
}

}  // namespace asapp
