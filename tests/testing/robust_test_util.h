// Helpers of the robust (--robust gnc-tls) end-to-end tests of the process executors: a small
// graph with planted outliers written to a file, and the rejected edges read back from a run's
// outliers.csv (one row per edge in graph order; docs/INTERFACES.md "asapp solve --robust").
#ifndef ASAPP_TESTS_TESTING_ROBUST_TEST_UTIL_H_
#define ASAPP_TESTS_TESTING_ROBUST_TEST_UTIL_H_

#include <cstdint>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "asapp/graph/outliers.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/symbol_key.h"
#include "solver/solver_test_graphs.h"
#include "testing/test_util.h"

namespace asapp::testing {

/// The same graph with GTSAM symbol keys: pose k becomes letter 'a' + its robot of the contiguous
/// partition into `robots`, at its index inside that robot (what per-robot files need).
inline PoseGraph WithSymbolKeys(const PoseGraph& graph, int robots) {
  const Partition partition = PartitionGraph(graph, robots);
  std::vector<std::uint64_t> ids(graph.num_poses());
  for (std::size_t k = 0; k < ids.size(); ++k)
    ids[k] = MakeSymbolKey(static_cast<char>('a' + partition.robot_of_pose[k]), partition.local_index[k]);
  return PoseGraph(graph.dim(), std::move(ids), graph.measurements());
}

/// An 80-pose survey with 30% of its loop closures replaced by random ones, written to
/// dir/planted.g2o; the planted edges' indices into *planted. With `symbol_robots` > 0 its poses
/// carry symbol keys of that many robots (WithSymbolKeys; the same edges are planted).
inline std::string WritePlantedSurvey(const std::string& dir, std::set<std::size_t>* planted, int symbol_robots = 0) {
  PlantedOutliers corrupted = PlantOutliers(CalibratedSurvey2D(80, 10, 7), 0.3, 1);
  if (symbol_robots > 0) corrupted.graph = WithSymbolKeys(corrupted.graph, symbol_robots);
  planted->clear();
  planted->insert(corrupted.planted.begin(), corrupted.planted.end());
  const std::string path = dir + "/planted.g2o";
  WriteG2o(path, corrupted.graph);
  return path;
}

/// Row indices (edge order) whose inlier column is 0; *rows the number of edge rows.
inline std::set<std::size_t> RejectedInCsv(const std::string& path, std::size_t* rows) {
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);  // header
  std::set<std::size_t> rejected;
  std::size_t e = 0;
  for (; std::getline(in, line); ++e)
    if (!line.empty() && line.back() == '0') rejected.insert(e);
  *rows = e;
  return rejected;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_TESTING_ROBUST_TEST_UTIL_H_
