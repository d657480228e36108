/// \file
/// IdTranslatingTransport: a Transport decorator for executors whose robots live in different
/// processes (mpi, lcm). Agents name poses by index into their process's PoseGraph; processes
/// that read different files (--robot-graph) index differently, so on the wire poses are named by
/// vertex id (the g2o id or symbol key). Outgoing separators are translated index -> id, incoming
/// ones id -> index (pose lists and the endpoints of edge weights). A sender's separators can
/// include poses this process's graph does not hold (shared with a third robot only); those
/// become kUnknownPose, which the cache skips, and edge weights naming them are dropped.
#ifndef ASAPP_TRANSPORT_ID_TRANSLATION_H_
#define ASAPP_TRANSPORT_ID_TRANSLATION_H_

#include <cstdint>

#include "asapp/graph/pose_graph.h"
#include "asapp/transport/transport.h"

namespace asapp {

/// See file comment. `inner` and `graph` must outlive it.
class IdTranslatingTransport : public Transport, private MessageHandler {
 public:
  IdTranslatingTransport(Transport& inner, const PoseGraph& graph);

  void PublishSeparators(const SeparatorMessage& message) override;
  void PublishStatus(const StatusMessage& message) override { inner_.PublishStatus(message); }
  void Poll(MessageHandler& handler) override;
  double Now() const override { return inner_.Now(); }

  /// Index given to a received pose that this process's graph does not hold.
  static constexpr std::uint64_t kUnknownPose = ~std::uint64_t{0};

 private:
  void OnSeparators(const SeparatorMessage& message) override;
  void OnStatus(const StatusMessage& message) override;

  Transport& inner_;
  const PoseGraph& graph_;
  MessageHandler* target_ = nullptr;
  SeparatorMessage scratch_;  // reused: no allocation once sized
};

}  // namespace asapp

#endif  // ASAPP_TRANSPORT_ID_TRANSLATION_H_
