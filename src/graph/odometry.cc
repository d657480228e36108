#include "asapp/graph/odometry.h"

#include "asapp/graph/symbol_key.h"

namespace asapp {
namespace {

// The rule, with HasSymbolKeys (a pass over every id) decided once by the caller.
bool Odometry(const PoseGraph& graph, const RelativeMeasurement& m, bool symbols) {
  if (!IsOdometryPair(m.i, m.j, true)) return false;  // the id lookups only for consecutive poses
  return IsOdometryPair(m.i, m.j, !symbols || SymbolLetter(graph.id(m.i)) == SymbolLetter(graph.id(m.j)));
}

}  // namespace

bool IsOdometryEdge(const PoseGraph& graph, const RelativeMeasurement& m) {
  return Odometry(graph, m, graph.HasSymbolKeys());
}

std::vector<bool> OdometryMask(const PoseGraph& graph) {
  std::vector<bool> mask;
  mask.reserve(graph.num_measurements());
  const bool symbols = graph.HasSymbolKeys();
  for (const RelativeMeasurement& m : graph.measurements()) mask.push_back(Odometry(graph, m, symbols));
  return mask;
}

}  // namespace asapp
