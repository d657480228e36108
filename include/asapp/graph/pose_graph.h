/// \file
/// PoseGraph: the measurements of a PGO problem over n poses in SE(d), with the input's vertex ids.
///
/// Poses are indexed 0..n-1 in ascending order of their input ids (sparse ids are remapped; `ids`
/// maps back for output). With GTSAM symbol keys that order groups each robot's poses together.
/// An optional initial estimate comes from the input's VERTEX lines.
#ifndef ASAPP_GRAPH_POSE_GRAPH_H_
#define ASAPP_GRAPH_POSE_GRAPH_H_

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "asapp/geometry/pose.h"
#include "asapp/graph/measurement.h"

namespace asapp {

/// A pose graph with its vertex ids (see file comment). Class invariant after Validate():
/// every measurement joins two distinct indices < num_poses(), all of the same dimension.
class PoseGraph {
 public:
  PoseGraph() = default;
  /// A graph of `ids.size()` poses in dimension d; ids must be ascending and distinct.
  PoseGraph(int d, std::vector<std::uint64_t> ids, Measurements measurements);

  int dim() const { return dim_; }
  std::size_t num_poses() const { return ids_.size(); }
  std::size_t num_measurements() const { return measurements_.size(); }
  const Measurements& measurements() const { return measurements_; }
  const std::vector<std::uint64_t>& ids() const { return ids_; }
  std::uint64_t id(std::size_t index) const { return ids_.at(index); }
  /// Index of an input id, or -1 when the graph has no such vertex.
  long IndexOf(std::uint64_t id) const;

  /// True when every id is a GTSAM symbol key (robot letter in the top 8 bits).
  bool HasSymbolKeys() const;

  /// Initial estimate from the input (empty when the input had no VERTEX lines).
  const Poses& initial_estimate() const { return initial_; }
  bool has_initial_estimate() const { return !initial_.empty(); }
  void set_initial_estimate(Poses poses);

  /// Number of connected components of the measurement graph (1 for a valid problem).
  std::size_t NumConnectedComponents() const;
  /// For each pose, the index of its connected component (component of pose 0 is 0).
  std::vector<std::size_t> ConnectedComponents() const;

 private:
  int dim_ = 0;
  std::vector<std::uint64_t> ids_;
  std::unordered_map<std::uint64_t, std::size_t> index_of_;
  Measurements measurements_;
  Poses initial_;
};

}  // namespace asapp

#endif  // ASAPP_GRAPH_POSE_GRAPH_H_
