/// \file
/// PairEdges: a graph's edges listed by their end poses, for the rule that names one of several
/// edges between the same two poses by its ends and its rank among them in input order (the
/// edge weights on the wire, transport/messages.h EdgeWeight, and every table built from them).
/// Add the edges in input order; a Cursor walks a list of mentions: the n-th mention of (i, j)
/// names the n-th edge between them.
#ifndef ASAPP_GRAPH_PAIR_EDGES_H_
#define ASAPP_GRAPH_PAIR_EDGES_H_

#include <cstddef>
#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace asapp {

class PairEdges {
 public:
  /// `edge` (any numbering) joins i -> j; call in input order.
  void Add(std::size_t i, std::size_t j, std::size_t edge) { edges_[{i, j}].push_back(edge); }
  /// The n-th edge (0-based) added for i -> j, or nullopt when there are fewer.
  std::optional<std::size_t> Nth(std::size_t i, std::size_t j, std::size_t n) const {
    const auto it = edges_.find({i, j});
    if (it == edges_.end() || n >= it->second.size()) return std::nullopt;
    return it->second[n];
  }

  /// Mentions in order: Next(i, j) names the edge the next mention of i -> j means.
  class Cursor {
   public:
    explicit Cursor(const PairEdges& edges) : edges_(&edges) {}
    std::optional<std::size_t> Next(std::size_t i, std::size_t j) { return edges_->Nth(i, j, seen_[{i, j}]++); }

   private:
    const PairEdges* edges_;
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> seen_;
  };

 private:
  std::map<std::pair<std::size_t, std::size_t>, std::vector<std::size_t>> edges_;
};

}  // namespace asapp

#endif  // ASAPP_GRAPH_PAIR_EDGES_H_
