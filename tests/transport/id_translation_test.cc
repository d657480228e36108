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

}  // namespace
}  // namespace asapp
