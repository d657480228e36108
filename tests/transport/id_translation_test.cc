// IdTranslatingTransport: poses travel by vertex id; incoming poses whose id the receiving graph
// does not hold (a per-robot graph knows only its own shared edges' neighbour poses) become
// kUnknownPose, which the neighbour cache skips.
#include <gtest/gtest.h>

#include "asapp/graph/g2o_io.h"
#include "asapp/transport/id_translation.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

/// Hands the queued messages to the handler on Poll; remembers what was published.
class Loopback : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { published.push_back(m); }
  void PublishStatus(const StatusMessage&) override {}
  void Poll(MessageHandler& handler) override {
    for (const SeparatorMessage& m : incoming) handler.OnSeparators(m);
    incoming.clear();
  }
  double Now() const override { return 0.0; }
  std::vector<SeparatorMessage> incoming, published;
};

class Collect : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override { got.push_back(m); }
  void OnStatus(const StatusMessage&) override {}
  std::vector<SeparatorMessage> got;
};

SeparatorMessage Message(std::vector<std::uint64_t> ids, int d, int r) {
  SeparatorMessage m;
  m.robot = 1;
  m.d = d;
  m.r = r;
  m.poses = std::move(ids);
  m.values.resize(r, (d + 1) * static_cast<Index>(m.poses.size()));
  for (Index j = 0; j < m.values.cols(); ++j) m.values.col(j).setConstant(static_cast<double>(j));
  return m;
}

TEST(IdTranslatingTransport, MarksUnknownPosesAndTranslatesKnownOnes) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));  // ids 0..11
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  const SeparatorMessage sent = Message({3, 999, 5}, 2, 3);
  inner.incoming.push_back(sent);
  Collect handler;
  wire.Poll(handler);
  ASSERT_EQ(handler.got.size(), 1u);
  const SeparatorMessage& m = handler.got[0];
  ASSERT_EQ(m.poses.size(), 3u);
  EXPECT_EQ(m.poses[0], static_cast<std::uint64_t>(graph.IndexOf(3)));
  EXPECT_EQ(m.poses[1], IdTranslatingTransport::kUnknownPose);
  EXPECT_EQ(m.poses[2], static_cast<std::uint64_t>(graph.IndexOf(5)));
  EXPECT_EQ(m.values, sent.values);
}

TEST(IdTranslatingTransport, PublishesVertexIds) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  wire.PublishSeparators(Message({0, 4}, 2, 3));  // indices
  ASSERT_EQ(inner.published.size(), 1u);
  EXPECT_EQ(inner.published[0].poses, (std::vector<std::uint64_t>{graph.id(0), graph.id(4)}));
}

// Robust runs: the endpoints of the owners' edge weights are translated too; a weight naming a
// pose this graph lacks (an edge between the sender and a third robot) is dropped.
TEST(IdTranslatingTransport, TranslatesEdgeWeightEndpointsBothWays) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));  // symbol keys: ids are not indices
  ASSERT_NE(graph.id(1), 1u);
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  SeparatorMessage out = Message({0}, 2, 3);
  out.edge_weights = {{1, 2, 0.25}, {2, 5, 1.0}};
  wire.PublishSeparators(out);
  ASSERT_EQ(inner.published.size(), 1u);
  const auto& sent = inner.published[0].edge_weights;
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_EQ(sent[0].i, graph.id(1));
  EXPECT_EQ(sent[0].j, graph.id(2));
  EXPECT_EQ(sent[1].j, graph.id(5));
  EXPECT_EQ(sent[0].weight, 0.25);

  SeparatorMessage in = Message({graph.id(3)}, 2, 3);
  in.edge_weights = {{graph.id(4), graph.id(6), 0.0}, {graph.id(4), 123456789ULL, 1.0}, {graph.id(7), graph.id(3), 0.5}};
  inner.incoming.push_back(in);
  Collect handler;
  wire.Poll(handler);
  ASSERT_EQ(handler.got.size(), 1u);
  const auto& got = handler.got[0].edge_weights;
  ASSERT_EQ(got.size(), 2u) << "the weight naming an unknown pose must be dropped";
  EXPECT_EQ(got[0].i, 4u);
  EXPECT_EQ(got[0].j, 6u);
  EXPECT_EQ(got[0].weight, 0.0);
  EXPECT_EQ(got[1].i, 7u);
  EXPECT_EQ(got[1].j, 3u);
  EXPECT_EQ(got[1].weight, 0.5);
}

}  // namespace
}  // namespace asapp
